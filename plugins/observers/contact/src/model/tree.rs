//! Binary regression trees: the node array, prediction, the exact greedy grower and the
//! single CART tree of thesis Ch. 1.
//!
//! # Split finding
//!
//! Splits are found by **exact greedy search on sorted feature values** (no histograms):
//! every column is sorted once per fit; each node owns a contiguous segment of every
//! column's sorted row order, scanned left to right to evaluate every boundary between two
//! distinct values, and partitioned stably for the children. A level therefore costs
//! O(rows × features) and no re-sorting happens below the root.
//!
//! The grower is second order (XGBoost's formulation): with gradient sums `G` and hessian
//! sums `H`, a node's score is `G²/(H+λ)`, a split's gain is
//! `G_L²/(H_L+λ) + G_R²/(H_R+λ) − G²/(H+λ)` and a leaf's weight is `−G/(H+λ)`. CART with
//! squared loss is the special case `g = −y`, `h = 1`, `λ = 0`: the gain is then exactly the
//! reduction of the sum of squared errors and the leaf weight is the mean target.

use super::dataset::Dataset;
use super::error::{ModelError, Result};
use super::ErrorModel;

/// One node of a [`Tree`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Node {
    /// Internal node: rows with `x[feature] < threshold` go to `left`, others to `right`.
    Split {
        /// Column index of the tested feature.
        feature: usize,
        /// Split value; `x < threshold` goes left.
        threshold: f64,
        /// Index of the left child in the tree's node array.
        left: usize,
        /// Index of the right child in the tree's node array.
        right: usize,
        /// Where a missing (NaN) feature goes; `false` (right) for trees trained here.
        default_left: bool,
        /// Loss reduction of this split (feature importance by gain sums these).
        gain: f64,
    },
    /// Leaf: contributes `value` to the prediction.
    Leaf {
        /// The leaf's output (for boosted trees already multiplied by the learning rate).
        value: f64,
    },
}

/// A binary tree stored as a node array with the root at index 0.
///
/// Invariant (checked by [`Tree::new`]): every child index is larger than its parent's, so
/// traversal always terminates.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    nodes: Vec<Node>,
    /// The same tree in the inference layout (see [`Packed`]), derived from `nodes`.
    packed: Vec<Packed>,
    /// Leaf values by packed index (0 for splits).
    values: Vec<f64>,
    /// Depth of the deepest leaf: the number of steps of every walk.
    depth: usize,
}

/// A node in the inference layout, breadth-first. A leaf is a node whose two children are
/// itself, so every prediction walks exactly `depth` steps and reads the value where it
/// ends: the walk has no data-dependent branch (the observer walks 17 joints × 50 trees
/// every control step, and with an exit test per node it was bound by mispredicted
/// branches), and the walks of successive trees overlap in the processor.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Packed {
    /// Split threshold (0 for a leaf, whose children are both itself).
    threshold: f64,
    /// Index of the left child.
    left: u32,
    /// Index of the right child.
    right: u32,
    /// Tested feature (0 for a leaf: any feature the tree reads, since both ways lead back).
    feature: u16,
    /// Whether a missing (NaN) feature goes left.
    default_left: bool,
}

/// Number of trees [`accumulate`] walks side by side.
const LOCKSTEP: usize = 8;

/// `start` plus the outputs of `trees`, added in tree order (so the sum is the one of a tree
/// after tree loop, bit for bit), walking up to [`LOCKSTEP`] trees side by side: their node
/// loads are independent, so they overlap instead of waiting for each other.
pub(crate) fn accumulate(trees: &[Tree], start: f64, feature: impl Fn(usize) -> f64) -> f64 {
    let mut sum = start;
    for group in trees.chunks(LOCKSTEP) {
        let depth = group.iter().map(|t| t.depth).max().unwrap_or(0);
        let mut at = [0usize; LOCKSTEP];
        for _ in 0..depth {
            // A shallower tree's walk stays on its leaf (a leaf's children are itself).
            for (t, i) in group.iter().zip(at.iter_mut()) {
                let n = &t.packed[*i];
                let x = feature(usize::from(n.feature));
                let go_left = (x < n.threshold) | (x.is_nan() & n.default_left);
                *i = if go_left { n.left } else { n.right } as usize;
            }
        }
        for (t, &i) in group.iter().zip(&at) {
            sum += t.values[i];
        }
    }
    sum
}

/// The breadth-first packed layout of checked `nodes`: nodes, leaf values, depth.
fn pack(nodes: &[Node]) -> Result<(Vec<Packed>, Vec<f64>, usize)> {
    let too_big = || ModelError::InvalidModel("tree too large for the inference layout".into());
    let mut packed = Vec::with_capacity(nodes.len());
    let mut values = Vec::with_capacity(nodes.len());
    // (original index, depth) of each packed slot, filled in breadth-first order.
    let mut order = vec![(0usize, 0usize)];
    let mut depth = 0;
    let mut k = 0;
    while k < order.len() {
        let (original, d) = order[k];
        depth = depth.max(d);
        let slot = u32::try_from(k).map_err(|_| too_big())?;
        let (node, value) = match nodes[original] {
            Node::Leaf { value } => (
                Packed {
                    threshold: 0.0,
                    left: slot,
                    right: slot,
                    feature: 0,
                    default_left: false,
                },
                value,
            ),
            Node::Split {
                feature,
                threshold,
                left,
                right,
                default_left,
                ..
            } => {
                let first = u32::try_from(order.len()).map_err(|_| too_big())?;
                order.push((left, d + 1));
                order.push((right, d + 1));
                (
                    Packed {
                        threshold,
                        left: first,
                        right: first + 1,
                        feature: u16::try_from(feature).map_err(|_| too_big())?,
                        default_left,
                    },
                    0.0,
                )
            }
        };
        packed.push(node);
        values.push(value);
        k += 1;
    }
    Ok((packed, values, depth))
}

impl Tree {
    /// Builds a tree from nodes, checking child indices and values.
    pub fn new(nodes: Vec<Node>) -> Result<Self> {
        if nodes.is_empty() {
            return Err(ModelError::InvalidModel(
                "a tree needs at least one node".into(),
            ));
        }
        for (i, node) in nodes.iter().enumerate() {
            match *node {
                Node::Split {
                    threshold,
                    left,
                    right,
                    gain,
                    ..
                } => {
                    for child in [left, right] {
                        if child <= i || child >= nodes.len() {
                            return Err(ModelError::InvalidModel(format!(
                                "node {i}: child {child} must lie in {}..{}",
                                i + 1,
                                nodes.len()
                            )));
                        }
                    }
                    if !threshold.is_finite() || !gain.is_finite() {
                        return Err(ModelError::InvalidModel(format!(
                            "node {i}: non-finite threshold or gain"
                        )));
                    }
                }
                Node::Leaf { value } => {
                    if !value.is_finite() {
                        return Err(ModelError::InvalidModel(format!(
                            "node {i}: non-finite leaf value"
                        )));
                    }
                }
            }
        }
        let (packed, values, depth) = pack(&nodes)?;
        Ok(Self {
            nodes,
            packed,
            values,
            depth,
        })
    }

    /// A tree that is a single leaf.
    pub fn leaf(value: f64) -> Self {
        Self {
            nodes: vec![Node::Leaf { value }],
            packed: vec![Packed {
                threshold: 0.0,
                left: 0,
                right: 0,
                feature: 0,
                default_left: false,
            }],
            values: vec![value],
            depth: 0,
        }
    }

    /// The node array (root first).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Largest feature index tested, or `None` for a single leaf.
    pub fn max_feature(&self) -> Option<usize> {
        self.nodes
            .iter()
            .filter_map(|n| match *n {
                Node::Split { feature, .. } => Some(feature),
                Node::Leaf { .. } => None,
            })
            .max()
    }

    /// Depth of the deepest leaf (a single leaf has depth 0).
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.nodes.len()];
        let mut max = 0;
        for (i, node) in self.nodes.iter().enumerate() {
            max = max.max(depth[i]);
            if let Node::Split { left, right, .. } = *node {
                depth[left] = depth[i] + 1;
                depth[right] = depth[i] + 1;
            }
        }
        max
    }

    /// Number of leaves.
    pub fn n_leaves(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Leaf { .. }))
            .count()
    }

    /// The value of the leaf that `features` falls into.
    #[inline]
    pub fn predict(&self, features: &[f64]) -> f64 {
        self.predict_by(|j| features[j])
    }

    /// The value of the leaf reached when feature `j` reads `feature(j)`.
    #[inline]
    pub fn predict_by(&self, feature: impl Fn(usize) -> f64) -> f64 {
        let mut i = 0;
        for _ in 0..self.depth {
            let n = &self.packed[i];
            let x = feature(usize::from(n.feature));
            // Non-short-circuit `|` and `&`: both sides are cheap, and no branch is taken.
            let go_left = (x < n.threshold) | (x.is_nan() & n.default_left);
            i = if go_left { n.left } else { n.right } as usize;
        }
        self.values[i]
    }

    /// Adds each split's gain to `importance[feature]` (which must be long enough).
    pub fn add_gain_importance(&self, importance: &mut [f64]) {
        for node in &self.nodes {
            if let Node::Split { feature, gain, .. } = *node {
                importance[feature] += gain;
            }
        }
    }
}

/// Hyper-parameters of the grower (shared by the CART tree and the boosted ensemble).
#[derive(Debug, Clone, Copy)]
pub(crate) struct GrowParams {
    pub max_depth: usize,
    pub lambda: f64,
    pub gamma: f64,
    pub min_child_weight: f64,
    pub min_samples_leaf: usize,
    /// Multiplies every leaf weight (the learning rate for boosting, 1 for CART).
    pub leaf_scale: f64,
}

/// A feature value and the row it belongs to (sorted runs of these make up a column).
#[derive(Debug, Clone, Copy)]
struct Entry {
    value: f64,
    row: u32,
}

/// Every feature column as `(value, row)` entries sorted by value.
pub(crate) struct Presorted {
    order: Vec<Vec<Entry>>,
    n_rows: usize,
}

impl Presorted {
    /// Copies and sorts a validated data set.
    pub fn new(data: &Dataset) -> Result<Self> {
        data.validate()?;
        if data.n_features() == 0 {
            return Err(ModelError::InvalidParameter(
                "training needs at least one feature".into(),
            ));
        }
        if data.n_rows() > u32::MAX as usize {
            return Err(ModelError::InvalidParameter("more than 2^32 rows".into()));
        }
        let order = (0..data.n_features())
            .map(|j| {
                let mut col: Vec<Entry> = data
                    .features
                    .iter()
                    .enumerate()
                    .map(|(row, x)| Entry {
                        value: x[j],
                        row: row as u32,
                    })
                    .collect();
                col.sort_by(|a, b| a.value.total_cmp(&b.value));
                col
            })
            .collect();
        Ok(Self {
            order,
            n_rows: data.n_rows(),
        })
    }
}

/// The best split found for one node.
struct Candidate {
    gain: f64,
    feature: usize,
    /// Number of rows going left (a prefix of the node's segment in `feature`'s order).
    n_left: usize,
    threshold: f64,
}

/// Work item of the grower: a node owning `order[*][start..end]`.
struct Pending {
    start: usize,
    end: usize,
    depth: usize,
    /// Parent node index and whether this is its left child.
    parent: Option<(usize, bool)>,
}

/// Points the `(parent, is_left)` child slot at node `id` (no-op for the root).
pub(crate) fn link_child(nodes: &mut [Node], parent: Option<(usize, bool)>, id: usize) {
    if let Some((p, is_left)) = parent {
        if let Node::Split { left, right, .. } = &mut nodes[p] {
            if is_left {
                *left = id;
            } else {
                *right = id;
            }
        }
    }
}

/// Relative size below which a gain is treated as rounding noise: the gain of any split is at
/// most `Σ g²/h` (Cauchy–Schwarz), while floating-point error in it is ~1e-16 of that.
const NOISE_GAIN: f64 = 1e-10;

/// Grows one tree on gradients `grad` and hessians `hess`; also writes, for every row, the
/// value of the leaf it ends in (equal to `tree.predict(row)`) into `leaf_of_row`.
pub(crate) fn grow(
    data: &Presorted,
    grad: &[f64],
    hess: &[f64],
    params: &GrowParams,
    leaf_of_row: &mut [f64],
) -> Tree {
    let n = data.n_rows;
    let mut order = data.order.clone();
    let gh: Vec<[f64; 2]> = grad.iter().zip(hess).map(|(&g, &h)| [g, h]).collect();
    let mut go_left = vec![false; n];
    let mut scratch: Vec<Entry> = Vec::with_capacity(n);
    let mut nodes: Vec<Node> = Vec::new();
    let mut stack = vec![Pending {
        start: 0,
        end: n,
        depth: 0,
        parent: None,
    }];

    while let Some(item) = stack.pop() {
        let id = nodes.len();
        link_child(&mut nodes, item.parent, id);
        let rows = match order.first() {
            Some(first) => &first[item.start..item.end],
            None => &[][..],
        };
        let (mut g_sum, mut h_sum, mut bound) = (0.0, 0.0, 0.0);
        for e in rows {
            let [g, h] = gh[e.row as usize];
            g_sum += g;
            h_sum += h;
            if h > 0.0 {
                bound += g * g / h;
            }
        }
        let count = item.end - item.start;
        let best = if item.depth < params.max_depth
            && count >= 2 * params.min_samples_leaf.max(1)
            && h_sum >= 2.0 * params.min_child_weight
        {
            best_split(&order, &gh, params, &item, g_sum, h_sum)
        } else {
            None
        };
        match best {
            Some(c) if c.gain > params.gamma && c.gain > NOISE_GAIN * bound => {
                let mid = item.start + c.n_left;
                let split_order = &order[c.feature];
                for e in &split_order[item.start..mid] {
                    go_left[e.row as usize] = true;
                }
                for e in &split_order[mid..item.end] {
                    go_left[e.row as usize] = false;
                }
                for (f, col_order) in order.iter_mut().enumerate() {
                    if f == c.feature {
                        continue; // already partitioned: the left rows are a prefix
                    }
                    let seg = &mut col_order[item.start..item.end];
                    scratch.clear();
                    let mut write = 0;
                    for k in 0..seg.len() {
                        let e = seg[k];
                        if go_left[e.row as usize] {
                            seg[write] = e;
                            write += 1;
                        } else {
                            scratch.push(e);
                        }
                    }
                    seg[write..].copy_from_slice(&scratch);
                }
                nodes.push(Node::Split {
                    feature: c.feature,
                    threshold: c.threshold,
                    left: usize::MAX,
                    right: usize::MAX,
                    default_left: false,
                    gain: c.gain,
                });
                // Right is pushed first so the left subtree is numbered first (pre-order).
                stack.push(Pending {
                    start: mid,
                    end: item.end,
                    depth: item.depth + 1,
                    parent: Some((id, false)),
                });
                stack.push(Pending {
                    start: item.start,
                    end: mid,
                    depth: item.depth + 1,
                    parent: Some((id, true)),
                });
            }
            _ => {
                let value = -g_sum / (h_sum + params.lambda) * params.leaf_scale;
                let value = if value.is_finite() { value } else { 0.0 };
                for e in rows {
                    leaf_of_row[e.row as usize] = value;
                }
                nodes.push(Node::Leaf { value });
            }
        }
    }
    let (packed, values, depth) =
        pack(&nodes).expect("trees grown here have few nodes and features");
    Tree {
        nodes,
        packed,
        values,
        depth,
    }
}

/// Exact greedy scan of every boundary between distinct values of every feature.
fn best_split(
    order: &[Vec<Entry>],
    gh: &[[f64; 2]],
    params: &GrowParams,
    item: &Pending,
    g_sum: f64,
    h_sum: f64,
) -> Option<Candidate> {
    let lambda = params.lambda;
    let parent_score = g_sum * g_sum / (h_sum + lambda);
    let min_leaf = params.min_samples_leaf.max(1);
    let mut best: Option<Candidate> = None;
    for (f, col) in order.iter().enumerate() {
        let seg = &col[item.start..item.end];
        let (mut g_left, mut h_left) = (0.0, 0.0);
        // After including seg[k], seg[..=k] goes left; stop while min_leaf rows remain right.
        for (k, pair) in seg.windows(2).enumerate().take(seg.len() - min_leaf) {
            let [g, h] = gh[pair[0].row as usize];
            g_left += g;
            h_left += h;
            let n_left = k + 1;
            let (a, b) = (pair[0].value, pair[1].value);
            if n_left < min_leaf || a >= b {
                continue; // too few rows left, or equal values that cannot be separated
            }
            let h_right = h_sum - h_left;
            if h_left < params.min_child_weight || h_right < params.min_child_weight {
                continue;
            }
            let g_right = g_sum - g_left;
            let gain = g_left * g_left / (h_left + lambda) + g_right * g_right / (h_right + lambda)
                - parent_score;
            if best.as_ref().is_none_or(|c| gain > c.gain) {
                best = Some(Candidate {
                    gain,
                    feature: f,
                    n_left,
                    threshold: midpoint(a, b),
                });
            }
        }
    }
    best.filter(|c| c.gain.is_finite())
}

/// A threshold `t` with `a < t ≤ b` (the midpoint unless rounding makes it equal to `a`).
fn midpoint(a: f64, b: f64) -> f64 {
    let t = a * 0.5 + b * 0.5;
    if t > a && t <= b {
        t
    } else {
        b
    }
}

/// Hyper-parameters of a single [`RegressionTree`]; defaults are ours, not the thesis's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TreeParams {
    /// Maximum depth (root = depth 0); default 8.
    pub max_depth: usize,
    /// Minimum number of training rows in every leaf; default 1.
    pub min_samples_leaf: usize,
}

impl Default for TreeParams {
    fn default() -> Self {
        Self {
            max_depth: 8,
            min_samples_leaf: 1,
        }
    }
}

/// A single CART regression tree with squared loss (thesis Ch. 1).
#[derive(Debug, Clone, PartialEq)]
pub struct RegressionTree {
    pub(crate) tree: Tree,
    pub(crate) feature_names: Vec<String>,
}

impl RegressionTree {
    /// Fits a tree with the given parameters by exact greedy search (see the module docs).
    pub fn fit(data: &Dataset, params: &TreeParams) -> Result<Self> {
        let pre = Presorted::new(data)?;
        let grad: Vec<f64> = data.targets.iter().map(|y| -y).collect();
        let hess = vec![1.0; data.n_rows()];
        let grow_params = GrowParams {
            max_depth: params.max_depth,
            lambda: 0.0,
            gamma: 0.0,
            min_child_weight: 0.0,
            min_samples_leaf: params.min_samples_leaf.max(1),
            leaf_scale: 1.0,
        };
        let mut scratch = vec![0.0; data.n_rows()];
        let tree = grow(&pre, &grad, &hess, &grow_params, &mut scratch);
        Ok(Self {
            tree,
            feature_names: data.feature_names.clone(),
        })
    }

    /// Wraps an existing tree; its feature indices must be below `feature_names.len()`.
    pub fn from_tree(tree: Tree, feature_names: Vec<String>) -> Result<Self> {
        if let Some(f) = tree.max_feature().filter(|&f| f >= feature_names.len()) {
            return Err(ModelError::InvalidModel(format!(
                "tree tests feature {f} but only {} names are given",
                feature_names.len()
            )));
        }
        Ok(Self {
            tree,
            feature_names,
        })
    }

    /// The underlying tree.
    pub fn tree(&self) -> &Tree {
        &self.tree
    }

    /// Names of the input features, in column order.
    pub fn feature_names(&self) -> &[String] {
        &self.feature_names
    }

    /// Total SSE reduction per feature over all splits (index = feature column).
    pub fn feature_importance(&self) -> Vec<f64> {
        let mut importance = vec![0.0; self.feature_names.len()];
        self.tree.add_gain_importance(&mut importance);
        importance
    }
}

impl ErrorModel for RegressionTree {
    fn n_features(&self) -> usize {
        self.feature_names.len()
    }

    fn predict(&self, features: &[f64]) -> f64 {
        debug_assert_eq!(features.len(), self.feature_names.len());
        self.tree.predict(features)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The prediction by walking the [`Node`] array, the reference for the packed layout.
    fn walk(nodes: &[Node], x: &[f64]) -> f64 {
        let mut i = 0;
        loop {
            match nodes[i] {
                Node::Leaf { value } => return value,
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                    default_left,
                    ..
                } => {
                    let go_left = if x[feature].is_nan() {
                        default_left
                    } else {
                        x[feature] < threshold
                    };
                    i = if go_left { left } else { right };
                }
            }
        }
    }

    #[test]
    fn packed_layout_predicts_like_the_node_walk() {
        // A depth-first node order whose children are not adjacent (as XGBoost files and
        // hand-built trees may have): root splits x0 at 0; its left child splits x1 at 1
        // (NaN goes left); its right child is a leaf stored last.
        let split = |feature, threshold, left, right, default_left| Node::Split {
            feature,
            threshold,
            left,
            right,
            default_left,
            gain: 1.0,
        };
        let nodes = vec![
            split(0, 0.0, 1, 4, false),
            split(1, 1.0, 2, 3, true),
            Node::Leaf { value: -1.0 },
            Node::Leaf { value: 2.0 },
            Node::Leaf { value: 5.0 },
        ];
        let tree = Tree::new(nodes.clone()).unwrap();
        let values = [-2.0, -0.0, 0.0, 0.5, 1.0, 3.0, f64::NAN];
        for &a in &values {
            for &b in &values {
                let x = [a, b];
                let (got, want) = (tree.predict(&x), walk(&nodes, &x));
                assert_eq!(got.to_bits(), want.to_bits(), "x = {x:?}");
            }
        }
        // Every leaf is reachable, so the check above covered each path.
        assert_eq!(walk(&nodes, &[-1.0, 0.0]), -1.0);
        assert_eq!(walk(&nodes, &[-1.0, 2.0]), 2.0);
        assert_eq!(walk(&nodes, &[1.0, 0.0]), 5.0);
    }

    #[test]
    fn lockstep_sum_equals_the_tree_by_tree_sum_bit_for_bit() {
        // 11 trees of depths 0, 1, 2 (more than one group of 8, mixed depths, so shallow
        // walks wait on their leaves while deeper ones go on), thresholds spread so that
        // every path is taken somewhere on the grid below.
        let split = |feature, threshold, left, right| Node::Split {
            feature,
            threshold,
            left,
            right,
            default_left: feature == 1,
            gain: 1.0,
        };
        let trees: Vec<Tree> = (0..11)
            .map(|k| {
                let t = 0.3 * k as f64 - 1.5;
                match k % 3 {
                    0 => Tree::leaf(0.1 * k as f64),
                    1 => Tree::new(vec![
                        split(k % 2, t, 1, 2),
                        Node::Leaf { value: -0.7 * t },
                        Node::Leaf {
                            value: 1.0 / 3.0 + t,
                        },
                    ])
                    .unwrap(),
                    _ => Tree::new(vec![
                        split(0, t, 1, 4),
                        split(1, -t, 2, 3),
                        Node::Leaf { value: 0.25 * t },
                        Node::Leaf {
                            value: -1e-3 * k as f64,
                        },
                        Node::Leaf { value: 2.0 / 7.0 },
                    ])
                    .unwrap(),
                }
            })
            .collect();
        let grid = [-2.0, -0.9, -0.3, 0.0, 0.4, 1.1, 2.0, f64::NAN];
        for &a in &grid {
            for &b in &grid {
                let x = [a, b];
                let mut want = 0.5;
                for t in &trees {
                    want += t.predict(&x);
                }
                let got = accumulate(&trees, 0.5, |j| x[j]);
                assert_eq!(got.to_bits(), want.to_bits(), "x = {x:?}");
            }
        }
    }

    #[test]
    fn a_feature_index_beyond_the_packed_range_is_refused() {
        let nodes = vec![
            Node::Split {
                feature: usize::from(u16::MAX) + 1,
                threshold: 0.0,
                left: 1,
                right: 2,
                default_left: false,
                gain: 1.0,
            },
            Node::Leaf { value: 0.0 },
            Node::Leaf { value: 1.0 },
        ];
        assert!(Tree::new(nodes).is_err());
    }
}
