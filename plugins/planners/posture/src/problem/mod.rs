//! The posture-generation problem as written in a manifest (`tact pg solve MANIFEST.toml`):
//! the task description (contacts, gaze target, force bounds), the task-aware guess, the
//! person and the scene, and the solver settings.

use crate::parts::Part;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// A whole posture-generation manifest.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PgProblem {
    /// What to do: contacts, gaze, force class.
    pub task: TaskSpec,
    /// The task-aware initial guess, also the preferred posture of the cost.
    pub guess: GuessSpec,
    /// The person: posture and placement.
    pub human: HumanSpec,
    /// Fixed obstacles added by hand (chair, bed), as in the thesis.
    #[serde(default)]
    pub scene: SceneSpec,
    /// Solver settings.
    #[serde(default)]
    pub solver: SolverSpec,
}

/// The assistance task (thesis' 𝒯): contacts, the part looked at, the force class.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The task in words (kept in the result).
    pub description: String,
    /// Robot-human contacts (1 or 2).
    pub contacts: Vec<ContactSpec>,
    /// Body part whose sub-cloud average point the camera looks at (thesis: h^avg).
    #[serde(default = "default_look_at")]
    pub look_at: String,
    /// Contact-force lower bound in the contact frame (N): tangential x, y, normal z.
    #[serde(default = "default_f_min")]
    pub f_min: [f64; 3],
    /// Contact-force upper bound in the contact frame (N).
    #[serde(default = "default_f_max")]
    pub f_max: [f64; 3],
}

fn default_look_at() -> String {
    "Head".into()
}
/// The thesis' light-touch class (§3.4.3).
fn default_f_min() -> [f64; 3] {
    [-0.05, -0.05, 0.5]
}
fn default_f_max() -> [f64; 3] {
    [0.05, 0.05, 3.0]
}

/// One robot-human contact.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Robot surface making the contact (`RightHand` or `LeftHand`).
    pub robot_surface: String,
    /// Body part touched (one of the 16 part names).
    pub part: String,
    /// Initial (u, v) on the part's fitted surface, in [0, 1]².
    #[serde(default = "default_uv")]
    pub uv_guess: [f64; 2],
    /// Robot collision shapes not checked against this part's hull (the end-effector itself).
    #[serde(default)]
    pub exclude: Vec<String>,
}

fn default_uv() -> [f64; 2] {
    [0.5, 0.5]
}

/// The task-aware guess: base pose and the joints that differ from Pepper's stance.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuessSpec {
    /// Base x, y (m) and heading θ (rad) in the world.
    pub base: [f64; 3],
    /// Joint values (rad); the others take Pepper's stance.
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
}

/// The person's posture and placement.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanSpec {
    /// `seated` (on a chair) or `lying` (supine on a bed).
    pub posture: String,
    /// Position of the pelvis in the floor plane (m).
    #[serde(default)]
    pub position: [f64; 2],
    /// Heading of the person about z (rad).
    #[serde(default)]
    pub yaw: f64,
    /// Seed of the depth noise of the synthetic view.
    #[serde(default)]
    pub seed: u64,
}

/// Hand-placed obstacles.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Axis-aligned boxes (world frame).
    #[serde(default)]
    pub boxes: Vec<BoxSpec>,
}

/// An axis-aligned box obstacle.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Name used in reports.
    pub name: String,
    /// Centre (m).
    pub centre: [f64; 3],
    /// Half extents (m).
    pub half_extents: [f64; 3],
}

/// SQP settings and convergence tolerances.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Iteration cap.
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// QP backend of the subproblems: `active-set` or `clarabel`.
    #[serde(default = "default_backend")]
    pub backend: String,
    /// Clearance kept between robot shapes and hulls or obstacles (m).
    #[serde(default = "default_clearance")]
    pub clearance: f64,
}

fn default_iterations() -> usize {
    100
}
fn default_backend() -> String {
    "active-set".into()
}
fn default_clearance() -> f64 {
    0.01
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            max_iterations: default_iterations(),
            backend: default_backend(),
            clearance: default_clearance(),
        }
    }
}

impl PgProblem {
    /// Reads and checks a manifest; errors name the file and the key at fault.
    pub fn from_file(path: &Path) -> Result<PgProblem, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        PgProblem::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses and checks manifest text.
    pub fn from_toml(text: &str) -> Result<PgProblem, String> {
        let p: PgProblem = toml::from_str(text).map_err(|e| e.to_string())?;
        p.check()?;
        Ok(p)
    }

    /// Checks what serde cannot: part names, surfaces, postures, bounds, backend.
    pub fn check(&self) -> Result<(), String> {
        if self.task.contacts.is_empty() {
            return Err("task.contacts: at least one contact is needed".into());
        }
        for (i, c) in self.task.contacts.iter().enumerate() {
            c.part
                .parse::<Part>()
                .map_err(|e| format!("task.contacts[{i}].part: {e}"))?;
            if !matches!(c.robot_surface.as_str(), "RightHand" | "LeftHand") {
                return Err(format!(
                    "task.contacts[{i}].robot_surface: `{}` is not a Pepper hand surface (RightHand, LeftHand)",
                    c.robot_surface
                ));
            }
            if c.uv_guess.iter().any(|x| !(0.0..=1.0).contains(x)) {
                return Err(format!(
                    "task.contacts[{i}].uv_guess: {:?} is outside [0, 1]²",
                    c.uv_guess
                ));
            }
        }
        self.task
            .look_at
            .parse::<Part>()
            .map_err(|e| format!("task.look_at: {e}"))?;
        for k in 0..3 {
            if self.task.f_min[k] > self.task.f_max[k] {
                return Err(format!(
                    "task.f_min[{k}] = {} is greater than task.f_max[{k}] = {}",
                    self.task.f_min[k], self.task.f_max[k]
                ));
            }
        }
        if !matches!(self.human.posture.as_str(), "seated" | "lying") {
            return Err(format!(
                "human.posture: `{}` is not `seated` or `lying`",
                self.human.posture
            ));
        }
        if !matches!(self.solver.backend.as_str(), "active-set" | "clarabel") {
            return Err(format!(
                "solver.backend: `{}` is not `active-set` or `clarabel`",
                self.solver.backend
            ));
        }
        Ok(())
    }

    /// The contact parts, in contact order.
    pub fn contact_parts(&self) -> Vec<Part> {
        self.task
            .contacts
            .iter()
            .map(|c| c.part.parse().expect("checked"))
            .collect()
    }
}
