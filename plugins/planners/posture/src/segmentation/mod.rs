//! Segmentation of a perceived frame into 16 body-part sub-clouds (thesis §3.3.2).
//!
//! On the frame's likelihood maps, depth image and keypoints only:
//! 1. each part's likelihood is thresholded at σ = 40 % into a binary mask;
//! 2. the masks are dilated (a square of `dilation_px`), closing small holes and widening
//!    the borders;
//! 3. the head mask gets an ellipse of a head's width and height (at the depth measured at
//!    the face centre) around the face-centre keypoint;
//! 4. the torso mask gets the polygon of the visible shoulder and hip keypoints (at least 3),
//!    and the masks of the parts that occlude the torso (upper arms, forearms, hands) are
//!    subtracted from it where they respond at least as strongly as the torso, as
//!    thresholded, before their dilation. (Subtracting the dilated masks everywhere gave the
//!    torso's pixels along the arm and at the shoulder, where the arm's response spreads over
//!    the torso, to the arm: 1090 of the left upper arm's 5351 points in
//!    tests/perc_segmentation.rs' front view, and still 712 with the undilated masks.)
//! 5. a pixel in several masks goes to the part of highest likelihood there (the thesis does
//!    not say how overlaps are resolved; this keeps the sub-clouds disjoint);
//! 6. every pixel with depth is back-projected with the intrinsics, except those next to a
//!    pixel without depth or across a jump of more than `cluster_tolerance` (a time-of-flight
//!    camera's mixed "flying" pixels sit there, and the ones that land within a centimetre of
//!    a surface pass any density filter: on the seated person's back, seen over the chair,
//!    they raised the fit's MSE from 0.2 to 1.1 mm² with a 13 mm worst point);
//! 7. outlier filtering: a point needs `min_neighbours` points of its part within
//!    `neighbour_radius` in its image neighbourhood (removes flying pixels and speckle), and
//!    only the connected pieces (8-neighbours closer than `cluster_tolerance` in 3D) of at
//!    least `min_cluster_fraction` of the part's largest piece are kept (removes the
//!    background a dilated mask or a spurious response picked up);
//! 8. the points go to the world frame, and each sub-cloud is voxel down-sampled to at most
//!    `max_points`, aiming at it (≈ 3000 on the contact part, as in the thesis' Table 3.1;
//!    2348 to 2986 on the clouds of tests/perc_segmentation.rs).
//!
//! Steps 6–7 use the image's organisation (neighbours are pixels), as PCL does for organised
//! clouds, so no k-d tree is needed.

use crate::cloud::voxel_downsample;
use crate::parts::{Part, PartClouds};
use crate::perception::scene::NOTHING;
use crate::perception::{Frame, KeypointKind};
use nalgebra::Vector3;

/// Settings of the segmentation.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentOptions {
    /// Likelihood threshold σ of a mask.
    pub threshold: f32,
    /// Dilation half-width (pixels).
    pub dilation_px: usize,
    /// Head width and height (m) of the ellipse around the face centre.
    pub head_size: (f64, f64),
    /// Keypoints below this confidence are not used.
    pub keypoint_confidence: f64,
    /// Half-width of the neighbourhood of the outlier filter (pixels).
    pub neighbour_window: usize,
    /// Radius within which neighbours count (m).
    pub neighbour_radius: f64,
    /// Neighbours a point needs to be kept.
    pub min_neighbours: usize,
    /// Largest 3D gap (m) between neighbouring pixels of one connected piece (and largest
    /// depth jump to a 4-neighbour of a point the edge filter keeps).
    pub cluster_tolerance: f64,
    /// Drop the points on depth edges (next to no depth or to a jump).
    pub edge_filter: bool,
    /// Pieces smaller than this fraction of the part's largest piece are dropped.
    pub min_cluster_fraction: f64,
    /// Most points a sub-cloud keeps after voxel down-sampling.
    pub max_points: usize,
}

impl Default for SegmentOptions {
    /// The thesis' σ = 40 %; a 2-pixel dilation; a 0.16 × 0.22 m head (adult head breadth and
    /// chin-to-vertex height); keypoints at σ too; at least 4 of the 24 neighbours in a
    /// 5 × 5 window within 1.5 cm (at 1 m a pixel spans 2.4 mm, so a surface point has
    /// 20 or more); pieces joined across gaps under 2 cm; pieces of a quarter of the
    /// largest kept; 3000 points.
    fn default() -> Self {
        SegmentOptions {
            threshold: 0.4,
            dilation_px: 2,
            head_size: (0.16, 0.22),
            keypoint_confidence: 0.4,
            neighbour_window: 2,
            neighbour_radius: 0.015,
            min_neighbours: 4,
            cluster_tolerance: 0.02,
            edge_filter: true,
            min_cluster_fraction: 0.25,
            max_points: 3000,
        }
    }
}

/// The segmentation of one frame.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// The 16 sub-clouds in the world frame, down-sampled.
    pub clouds: PartClouds,
    /// Per pixel, the part index it was assigned to after filtering, [`NOTHING`] if none.
    pub labels: Vec<u8>,
    /// Points per part after filtering, before down-sampling.
    pub filtered_points: [usize; Part::COUNT],
}

/// The parts whose masks are subtracted from the torso's (they lie in front of it).
pub const TORSO_OCCLUDERS: [Part; 6] = [
    Part::RUpperArm,
    Part::RForearm,
    Part::RHand,
    Part::LUpperArm,
    Part::LForearm,
    Part::LHand,
];

/// Segments `frame` into 16 sub-clouds.
pub fn segment(frame: &Frame, options: &SegmentOptions) -> Segmentation {
    let sensor = &frame.sensor;
    let (w, h) = (sensor.width, sensor.height);
    let n = w * h;
    // 1. Thresholded masks; 2. dilated.
    // Only the pixels of a part's map cells at or above σ and their neighbour cells can
    // reach σ by interpolation; the work of each part is kept to their box.
    let boxes: Vec<Option<(usize, usize, usize, usize)>> = Part::ALL
        .iter()
        .map(|&p| cell_box(frame, p, options.threshold, options.dilation_px))
        .collect();
    let like: Vec<Vec<f32>> = Part::ALL
        .iter()
        .zip(&boxes)
        .map(|(&p, b)| match b {
            Some(b) => frame.likelihood.upsample_in(p, w, h, *b),
            None => vec![0.0; n],
        })
        .collect();
    let thresholded: Vec<Vec<bool>> = like
        .iter()
        .map(|l| l.iter().map(|&v| v >= options.threshold).collect())
        .collect();
    let mut masks: Vec<Vec<bool>> = thresholded
        .iter()
        .zip(&boxes)
        .map(|(m, b)| match b {
            Some(b) => dilate(m, w, h, options.dilation_px, *b),
            None => m.clone(),
        })
        .collect();
    let keypoint = |k: KeypointKind| {
        frame
            .keypoint(k)
            .filter(|kp| kp.confidence >= options.keypoint_confidence)
    };
    // 3. The head ellipse at the face centre's measured depth.
    if let Some(face) = keypoint(KeypointKind::FaceCentre) {
        if let Some(z) = median_depth(frame, face.x, face.y, 3) {
            let a = options.head_size.0 / 2.0 * sensor.fx / z;
            let b = options.head_size.1 / 2.0 * sensor.fy / z;
            let head = &mut masks[Part::Head.index()];
            for_each_pixel_in_box(
                w,
                h,
                face.x - a,
                face.x + a,
                face.y - b,
                face.y + b,
                |x, y| {
                    let (dx, dy) = ((x as f64 + 0.5 - face.x) / a, (y as f64 + 0.5 - face.y) / b);
                    if dx * dx + dy * dy <= 1.0 {
                        head[y * w + x] = true;
                    }
                },
            );
        }
    }
    // 4. The torso polygon, then the occluders out of the torso.
    let corners: Vec<(f64, f64)> = [
        KeypointKind::RShoulder,
        KeypointKind::LShoulder,
        KeypointKind::LHip,
        KeypointKind::RHip,
    ]
    .into_iter()
    .filter_map(keypoint)
    .map(|k| (k.x, k.y))
    .collect();
    if corners.len() >= 3 {
        let (x0, x1) = min_max(corners.iter().map(|c| c.0));
        let (y0, y1) = min_max(corners.iter().map(|c| c.1));
        let torso = &mut masks[Part::Torso.index()];
        for_each_pixel_in_box(w, h, x0, x1, y0, y1, |x, y| {
            if inside_polygon(&corners, x as f64 + 0.5, y as f64 + 0.5) {
                torso[y * w + x] = true;
            }
        });
    }
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !masks[Part::Torso.index()][i] {
                continue;
            }
            let torso = like[Part::Torso.index()][i];
            if TORSO_OCCLUDERS
                .iter()
                .any(|p| thresholded[p.index()][i] && like[p.index()][i] >= torso)
            {
                masks[Part::Torso.index()][i] = false;
            }
        }
    }
    // 5. One part per pixel with depth; 6. back-projection (optical frame).
    let mut labels = vec![NOTHING; n];
    let mut points = vec![Vector3::zeros(); n];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let Some(z) = frame.depth_m(x, y) else {
                continue;
            };
            if options.edge_filter && on_depth_edge(frame, x, y, z, options.cluster_tolerance) {
                continue;
            }
            let best = Part::ALL
                .iter()
                .filter(|p| masks[p.index()][i])
                .map(|&p| (p, like[p.index()][i]))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((p, _)) = best {
                labels[i] = p.index() as u8;
                points[i] = sensor.back_project(x, y, z);
            }
        }
    }
    // 7. Outlier filter, then connected pieces.
    labels = radius_filter(&labels, &points, w, h, options);
    labels = keep_large_pieces(&labels, &points, w, h, options);
    // 8. World frame and down-sampling.
    let mut raw: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); Part::COUNT];
    for i in 0..n {
        if labels[i] != NOTHING {
            raw[labels[i] as usize].push(frame.camera.transform_point(&points[i]));
        }
    }
    let mut clouds = PartClouds::new();
    let mut filtered_points = [0; Part::COUNT];
    for p in Part::ALL {
        let pts = std::mem::take(&mut raw[p.index()]);
        filtered_points[p.index()] = pts.len();
        let kept = if pts.len() > options.max_points {
            downsample_to(&pts, options.max_points)
        } else {
            pts
        };
        clouds.set(p, kept);
    }
    Segmentation {
        clouds,
        labels,
        filtered_points,
    }
}

/// Voxel down-sampling to at most `target` points, aiming at it: a surface seen by a camera
/// keeps about C / v² points at voxel size v, so up to four secant steps on that law find
/// the size (where `cloud::voxel_size_for`'s 30 bisection steps took 40 % of the
/// segmentation's time), then the size grows by 2 % until at most `target` remain.
fn downsample_to(points: &[Vector3<f64>], target: usize) -> Vec<Vector3<f64>> {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(a, b), p| (a.inf(p), b.sup(p)),
    );
    // First guess: the bounding box's largest face spread over `target` cells.
    let d = hi - lo;
    let mut faces = [d.x * d.y, d.y * d.z, d.x * d.z];
    faces.sort_by(f64::total_cmp);
    let mut v = (faces[2] / target as f64).sqrt().max(1e-4);
    let mut out = voxel_downsample(points, v);
    for _ in 0..4 {
        if out.len() <= target && out.len() as f64 >= 0.97 * target as f64 {
            return out;
        }
        v *= (out.len() as f64 / target as f64).sqrt();
        out = voxel_downsample(points, v);
    }
    while out.len() > target {
        v *= 1.02;
        out = voxel_downsample(points, v);
    }
    out
}

/// The pixel box `(x0, x1, y0, y1)` (ends excluded) around the map cells of `part` at or
/// above `threshold`, widened by one cell and `margin` pixels; `None` if there is no such cell.
fn cell_box(
    frame: &Frame,
    part: Part,
    threshold: f32,
    margin: usize,
) -> Option<(usize, usize, usize, usize)> {
    let l = &frame.likelihood;
    let map = &l.maps[part.index()];
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    for cy in 0..l.height {
        for cx in 0..l.width {
            if map[cy * l.width + cx] >= threshold {
                (x0, x1, y0, y1) = (x0.min(cx), x1.max(cx), y0.min(cy), y1.max(cy));
            }
        }
    }
    if x0 == usize::MAX {
        return None;
    }
    let s = l.stride;
    let pad = s + margin;
    Some((
        (x0 * s).saturating_sub(pad),
        ((x1 + 1) * s + pad).min(frame.sensor.width),
        (y0 * s).saturating_sub(pad),
        ((y1 + 1) * s + pad).min(frame.sensor.height),
    ))
}

/// True if a 4-neighbour of pixel (x, y), of depth `z`, has no depth or one `jump` away.
fn on_depth_edge(frame: &Frame, x: usize, y: usize, z: f64, jump: f64) -> bool {
    let (w, h) = (frame.sensor.width, frame.sensor.height);
    [
        (x.wrapping_sub(1), y),
        (x + 1, y),
        (x, y.wrapping_sub(1)),
        (x, y + 1),
    ]
    .into_iter()
    .filter(|&(nx, ny)| nx < w && ny < h)
    .any(|(nx, ny)| frame.depth_m(nx, ny).is_none_or(|zn| (zn - z).abs() > jump))
}

/// Square dilation of half-width `r` (separable: rows, then columns) inside the pixel box
/// `(x0, x1, y0, y1)` (ends excluded), which must hold every set pixel with `r` to spare.
fn dilate(
    m: &[bool],
    w: usize,
    h: usize,
    r: usize,
    (x0, x1, y0, y1): (usize, usize, usize, usize),
) -> Vec<bool> {
    if r == 0 {
        return m.to_vec();
    }
    // Each pass keeps a running count of the set pixels in the window (O(1) per pixel).
    let pass = |src: &[bool],
                along: (usize, usize),
                across: (usize, usize),
                stride: usize,
                step: usize| {
        let mut out = vec![false; w * h];
        for line in across.0..across.1 {
            let at = |i: usize| line * step + i * stride;
            let (a, b) = along;
            let mut count = (a..(a + r).min(b)).filter(|&i| src[at(i)]).count();
            for i in a..b {
                if i + r < b && src[at(i + r)] {
                    count += 1;
                }
                if i > a + r && src[at(i - r - 1)] {
                    count -= 1;
                }
                out[at(i)] = count > 0;
            }
        }
        out
    };
    let rows = pass(m, (x0, x1), (y0, y1), 1, w);
    pass(&rows, (y0, y1), (x0, x1), w, 1)
}

/// Median valid depth (m) in the (2r+1)² window around (x, y).
fn median_depth(frame: &Frame, x: f64, y: f64, r: usize) -> Option<f64> {
    let (w, h) = (frame.sensor.width, frame.sensor.height);
    let (cx, cy) = (x as usize, y as usize);
    let mut d: Vec<f64> = (cy.saturating_sub(r)..=(cy + r).min(h - 1))
        .flat_map(|yy| (cx.saturating_sub(r)..=(cx + r).min(w - 1)).map(move |xx| (xx, yy)))
        .filter_map(|(xx, yy)| frame.depth_m(xx, yy))
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(d[d.len() / 2])
}

fn min_max(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

/// Calls `f` on every pixel whose centre may lie in [x0, x1] × [y0, y1], clipped to the image.
fn for_each_pixel_in_box(
    w: usize,
    h: usize,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    mut f: impl FnMut(usize, usize),
) {
    let clip = |v: f64, n: usize| v.clamp(0.0, (n - 1) as f64) as usize;
    for y in clip(y0.floor(), h)..=clip(y1.ceil(), h) {
        for x in clip(x0.floor(), w)..=clip(x1.ceil(), w) {
            f(x, y);
        }
    }
}

/// Even-odd point-in-polygon test.
fn inside_polygon(poly: &[(f64, f64)], x: f64, y: f64) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let ((xi, yi), (xj, yj)) = (poly[i], poly[j]);
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Drops points with fewer than `min_neighbours` same-part points within the radius in
/// their window.
fn radius_filter(
    labels: &[u8],
    points: &[Vector3<f64>],
    w: usize,
    h: usize,
    o: &SegmentOptions,
) -> Vec<u8> {
    let r = o.neighbour_window;
    let r2 = o.neighbour_radius * o.neighbour_radius;
    let mut out = labels.to_vec();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if labels[i] == NOTHING {
                continue;
            }
            let mut count = 0;
            'window: for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                for xx in x.saturating_sub(r)..=(x + r).min(w - 1) {
                    let j = yy * w + xx;
                    if j != i
                        && labels[j] == labels[i]
                        && (points[j] - points[i]).norm_squared() < r2
                    {
                        count += 1;
                        if count >= o.min_neighbours {
                            break 'window;
                        }
                    }
                }
            }
            if count < o.min_neighbours {
                out[i] = NOTHING;
            }
        }
    }
    out
}

/// Keeps, per part, the connected pieces of at least `min_cluster_fraction` of its largest.
fn keep_large_pieces(
    labels: &[u8],
    points: &[Vector3<f64>],
    w: usize,
    h: usize,
    o: &SegmentOptions,
) -> Vec<u8> {
    let n = w * h;
    let tol2 = o.cluster_tolerance * o.cluster_tolerance;
    let mut piece = vec![usize::MAX; n];
    // (part, size) of each piece.
    let mut pieces: Vec<(u8, usize)> = Vec::new();
    let mut stack = Vec::new();
    for start in 0..n {
        if labels[start] == NOTHING || piece[start] != usize::MAX {
            continue;
        }
        let id = pieces.len();
        let part = labels[start];
        let mut size = 0;
        piece[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = (i % w, i / w);
            for yy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for xx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let j = yy * w + xx;
                    if piece[j] == usize::MAX
                        && labels[j] == part
                        && (points[j] - points[i]).norm_squared() < tol2
                    {
                        piece[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        pieces.push((part, size));
    }
    let mut largest = [0usize; Part::COUNT];
    for &(part, size) in &pieces {
        largest[part as usize] = largest[part as usize].max(size);
    }
    (0..n)
        .map(|i| {
            if labels[i] == NOTHING {
                return NOTHING;
            }
            let (part, size) = pieces[piece[i]];
            if size as f64 >= o.min_cluster_fraction * largest[part as usize] as f64 {
                part
            } else {
                NOTHING
            }
        })
        .collect()
}
