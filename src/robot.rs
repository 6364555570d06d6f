//! The serial chain read from a MuJoCo model: bodies, hinge joints, frames, axes, inertias and
//! the torque motors that drive them.
//!
//! [`Robot::from_model`] accepts any serial chain of hinge joints, each driven by one direct
//! torque motor (`<motor joint=...>`), with bodies in any orientation, axes in any direction,
//! joints anchored anywhere in their body (`pos` on the joint), any reference angle (`ref`),
//! damping and armature. Bodies without a joint inside the chain are welded to their parent
//! and move with it; bodies whose subtree has no joint hang still off the world and play no
//! part in the dynamics. Everything else is refused with a one-line message that names the
//! element and the file.
//!
//! [`Robot::check_analytic`] refuses, in addition, what the engine models but the analytic
//! model of [`crate::dynamics`] does not: springs, friction loss, joint limits, contacts and
//! fluid forces. [`Robot::check_smooth`] refuses only the smooth forces the chain model leaves
//! out (springs, fluid forces); [`Robot::constraints`] lists what the engine's constraint
//! solver adds: joint friction loss (a dry friction of at most `frictionloss` N m against the
//! motion), and the limits and the contacts that act only where they are hit, with MuJoCo's
//! own collision filter (contype/conaffinity, one weld body, parent and child under
//! `filterparent`, `<contact><exclude>`) applied.

use std::path::PathBuf;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::mujoco::{DisableFlag, JointType, MjError, Model};

/// A model that cannot be used, or not with the analytic model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// MuJoCo could not load it.
    #[error(transparent)]
    Mujoco(#[from] MjError),
    /// It loaded, but smfel cannot drive it (or cannot mirror it analytically).
    #[error("{}: {reason}", path.display())]
    Unsupported {
        /// The model file.
        path: PathBuf,
        /// What is wrong with it, naming the element.
        reason: String,
    },
}

/// A moving rigid body of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// MJCF name (or `#id` when unnamed).
    pub name: String,
    /// MuJoCo body id.
    pub id: usize,
    /// Index of the parent in [`Robot::bodies`]; `None`: the world (static ancestors, if any,
    /// are folded into [`Body::pos`] and [`Body::quat`]).
    pub parent: Option<usize>,
    /// Origin of the body frame in the parent frame at q = qpos0 (m), MuJoCo's `body_pos`.
    pub pos: Vector3<f64>,
    /// Orientation of the body frame relative to the parent frame, MuJoCo's `body_quat`.
    pub quat: UnitQuaternion<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m), MuJoCo's `body_ipos`.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the body frame (kg m²):
    /// R(iquat) diag(body_inertia) R(iquat)ᵀ.
    pub inertia: Matrix3<f64>,
    /// Index of the body's joint in [`Robot::joints`]; `None`: welded to the parent.
    pub joint: Option<usize>,
}

/// A hinge joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// MJCF name (or `#id` when unnamed).
    pub name: String,
    /// MuJoCo joint id.
    pub id: usize,
    /// Index of the body it moves in [`Robot::bodies`].
    pub body: usize,
    /// Address in `qpos`.
    pub qpos_adr: usize,
    /// Address in `qvel` (the dof).
    pub dof_adr: usize,
    /// Unit axis in the body frame.
    pub axis: Vector3<f64>,
    /// Point on the axis in the body frame (m), MuJoCo's `jnt_pos`.
    pub anchor: Vector3<f64>,
    /// Reference angle (rad): at q = qpos0 the body sits at `pos`, `quat` (MJCF `ref`).
    pub qpos0: f64,
    /// Viscous damping D (N m s/rad): passive torque −D q̇.
    pub damping: f64,
    /// Armature (rotor inertia, kg m²), added to the diagonal of M(q).
    pub armature: f64,
    /// Spring stiffness (N m/rad).
    pub stiffness: f64,
    /// Dry friction loss (N m), a constraint in MuJoCo.
    pub frictionloss: f64,
    /// Whether the joint has limits (constraints in MuJoCo).
    pub limited: bool,
}

/// A direct torque motor on one joint: joint torque τ = gear · ctrl.
#[derive(Debug, Clone, PartialEq)]
pub struct Actuator {
    /// MJCF name (or `#id` when unnamed).
    pub name: String,
    /// MuJoCo actuator id (its index in `ctrl`).
    pub id: usize,
    /// Index of the driven joint in [`Robot::joints`].
    pub joint: usize,
    /// Gear: joint torque per unit of control.
    pub gear: f64,
    /// Control range (in control units, not torque), `Some` only when the actuator is
    /// `ctrllimited` and clamping is not disabled (`mjDSBL_CLAMPCTRL`).
    pub ctrl_range: Option<(f64, f64)>,
}

/// The serial chain of a MuJoCo model.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// The model file.
    pub path: PathBuf,
    /// Moving bodies, parent before child.
    pub bodies: Vec<Body>,
    /// Hinge joints from root to tip, in MuJoCo's joint order (joint j has qpos and dof j).
    pub joints: Vec<Joint>,
    /// Motors: `actuators[j]` drives `joints[j]`.
    pub actuators: Vec<Actuator>,
    /// Gravity (m/s²); zero when the gravity flag is disabled.
    pub gravity: Vector3<f64>,
    /// Whether passive forces act (`mjDSBL_PASSIVE` not set); without them damping is 0.
    pub passive: bool,
    /// Physics timestep (s).
    pub timestep_s: f64,
    /// MuJoCo's integrator ("RK4", "Euler", "implicit").
    pub integrator: &'static str,
}

/// `joint 'elbow'`, or `joint #3` when unnamed.
fn label(kind: &str, name: &str, id: usize) -> String {
    if name.is_empty() {
        format!("{kind} #{id}")
    } else {
        format!("{kind} '{name}'")
    }
}

fn display_name(name: &str, id: usize) -> String {
    if name.is_empty() {
        format!("#{id}")
    } else {
        name.to_string()
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn index(i: i32) -> Option<usize> {
    usize::try_from(i).ok()
}

impl Robot {
    /// Reads the serial chain of `model`, refusing what is not a chain of hinges driven by one
    /// plain torque motor each (see the module docs). The error names the element and the file.
    ///
    /// ```
    /// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml");
    /// let model = smfel::mujoco::Model::from_xml(path)?;
    /// let robot = smfel::robot::Robot::from_model(&model)?;
    /// assert_eq!(robot.dof(), 2);
    /// assert_eq!(robot.find_joint("elbow"), Some(1));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_model(model: &Model) -> Result<Robot, ModelError> {
        let path = model.path().to_path_buf();
        let fail = |reason: String| ModelError::Unsupported {
            path: path.clone(),
            reason,
        };
        let body_label = |b: usize| label("body", model.body_name(b), b);
        let joint_label = |j: usize| label("joint", model.joint_name(j), j);
        let act_label = |a: usize| label("actuator", model.actuator_name(a), a);

        if model.disabled(DisableFlag::Actuation) {
            return Err(fail(
                "the actuation flag is disabled (<flag actuation=\"disable\"/>): the motors \
                 would apply no torque"
                    .into(),
            ));
        }
        if model.ntendon() > 0 {
            return Err(fail(format!(
                "{} is not supported (tendons couple joints)",
                label("tendon", model.tendon_name(0), 0)
            )));
        }
        if model.neq() > 0 {
            return Err(fail(format!(
                "{} is not supported (equality constraints close or lock the chain)",
                label("equality constraint", model.equality_name(0), 0)
            )));
        }
        let dt = model.timestep_s();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(fail(format!("timestep {dt} s must be finite and positive")));
        }
        let gravity = if model.disabled(DisableFlag::Gravity) {
            Vector3::zeros()
        } else {
            v3(model.gravity())
        };
        if gravity.iter().any(|g| !g.is_finite()) {
            return Err(fail(format!("gravity {gravity:?} is not a finite vector")));
        }

        // Joints: hinges only.
        let njnt = model.njnt();
        for j in 0..njnt {
            match model.jnt_type(j) {
                Some(JointType::Hinge) => {}
                Some(other) => {
                    return Err(fail(format!(
                        "{} is a {other} joint; only hinge joints are supported",
                        joint_label(j)
                    )))
                }
                None => return Err(fail(format!("{} has an unknown type", joint_label(j)))),
            }
        }

        if model.nq() != model.nv() {
            return Err(fail(format!(
                "nq = {} differs from nv = {}; only hinge joints are supported",
                model.nq(),
                model.nv()
            )));
        }
        // Body tree: which bodies move, which subtrees hold joints.
        let nbody = model.nbody();
        let parents = model.body_parentid();
        let parent_of = |b: usize| -> Result<usize, ModelError> {
            match parents.get(b).copied().and_then(index) {
                Some(p) if p < b || b == 0 => Ok(p),
                _ => Err(fail(format!("{} has an invalid parent", body_label(b)))),
            }
        };
        let jntnum = model.body_jntnum();
        for (b, &num) in jntnum.iter().enumerate().skip(1) {
            if num > 1 {
                return Err(fail(format!(
                    "{} has {} joints; each body may carry at most one hinge",
                    body_label(b),
                    num
                )));
            }
        }
        let mut moving = vec![false; nbody];
        for b in 1..nbody {
            moving[b] = jntnum[b] > 0 || moving[parent_of(b)?];
        }
        let mut jointed_subtree = vec![false; nbody];
        for b in (1..nbody).rev() {
            if jntnum[b] > 0 {
                jointed_subtree[b] = true;
            }
            if jointed_subtree[b] {
                jointed_subtree[parent_of(b)?] = true;
            }
        }
        let mut jointed_child: Vec<Option<usize>> = vec![None; nbody];
        for (b, _) in jointed_subtree
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, j)| **j)
        {
            let p = parent_of(b)?;
            if let Some(first) = jointed_child[p] {
                let what = if p == 0 {
                    "the world carries two jointed subtrees".to_string()
                } else {
                    format!("{} branches", body_label(p))
                };
                return Err(fail(format!(
                    "{what}: {} and {} both lead to joints; only a serial chain is supported",
                    body_label(first),
                    body_label(b)
                )));
            }
            jointed_child[p] = Some(b);
        }

        // World poses of static bodies, to fold static ancestors into the first moving body.
        let mut static_pose = vec![(Vector3::zeros(), UnitQuaternion::identity()); nbody];
        let mut index_of = vec![None; nbody];
        let mut bodies = Vec::new();
        for b in 1..nbody {
            let p = parent_of(b)?;
            let pos = v3(model.body_pos()[b]);
            let rot = quat(model.body_quat()[b]);
            if !moving[b] {
                let (pp, pq) = static_pose[p];
                static_pose[b] = (pp + pq * pos, pq * rot);
                continue;
            }
            let (parent, pos, rot) = match index_of[p] {
                Some(i) => (Some(i), pos, rot),
                None => {
                    let (pp, pq) = static_pose[p];
                    (None, pp + pq * pos, pq * rot)
                }
            };
            let mass = model.body_mass()[b];
            let com = v3(model.body_ipos()[b]);
            let iq = quat(model.body_iquat()[b]);
            let d = v3(model.body_inertia()[b]);
            let r = iq.to_rotation_matrix().into_inner();
            let inertia = r * Matrix3::from_diagonal(&d) * r.transpose();
            let finite = pos.iter().chain(rot.coords.iter()).all(|v| v.is_finite())
                && mass.is_finite()
                && com.iter().chain(inertia.iter()).all(|v| v.is_finite());
            if !finite {
                return Err(fail(format!(
                    "{} has a non-finite position, orientation, mass or inertia",
                    body_label(b)
                )));
            }
            let jointed = jntnum[b] > 0;
            if mass < 0.0
                || (jointed && mass <= 0.0)
                || (mass == 0.0 && inertia.iter().any(|v| *v != 0.0))
            {
                return Err(fail(format!(
                    "{} has mass {mass} kg; moving bodies need a positive mass",
                    body_label(b)
                )));
            }
            index_of[b] = Some(bodies.len());
            bodies.push(Body {
                name: display_name(model.body_name(b), b),
                id: b,
                parent,
                pos,
                quat: rot,
                mass,
                com,
                inertia,
                joint: None,
            });
        }

        // Joints, root to tip.
        let passive = !model.disabled(DisableFlag::Passive);
        let mut joints: Vec<Joint> = Vec::with_capacity(njnt);
        for j in 0..njnt {
            let b = index(model.jnt_bodyid()[j])
                .ok_or_else(|| fail(format!("{} has an invalid body", joint_label(j))))?;
            let body = index_of
                .get(b)
                .copied()
                .flatten()
                .ok_or_else(|| fail(format!("{} is on a static body", joint_label(j))))?;
            let qpos_adr = model.jnt_qposadr().get(j).copied().and_then(index);
            let dof_adr = model.jnt_dofadr().get(j).copied().and_then(index);
            let (Some(qpos_adr), Some(dof_adr)) = (qpos_adr, dof_adr) else {
                return Err(fail(format!("{} has no qpos/dof address", joint_label(j))));
            };
            if qpos_adr != j || dof_adr != j {
                return Err(fail(format!(
                    "{} has qpos address {qpos_adr} and dof address {dof_adr}, expected {j}",
                    joint_label(j)
                )));
            }
            // Root to tip: each joint's body descends from the previous joint's body.
            if let Some(prev) = joints.last() {
                let mut k = Some(body);
                while let Some(i) = k {
                    if i == prev.body {
                        break;
                    }
                    k = bodies[i].parent;
                }
                if k.is_none() {
                    return Err(fail(format!(
                        "{} does not follow joint '{}' down the chain",
                        joint_label(j),
                        prev.name
                    )));
                }
            }
            let axis = v3(model.jnt_axis()[j]);
            let norm = axis.norm();
            let anchor = v3(model.jnt_pos()[j]);
            let joint = Joint {
                name: display_name(model.joint_name(j), j),
                id: j,
                body,
                qpos_adr,
                dof_adr,
                axis: axis / norm,
                anchor,
                qpos0: model.qpos0()[qpos_adr],
                damping: model.dof_damping()[dof_adr],
                armature: model.dof_armature()[dof_adr],
                stiffness: model.jnt_stiffness()[j],
                frictionloss: model.dof_frictionloss()[dof_adr],
                limited: model.jnt_limited()[j] != 0,
            };
            let numbers = [
                joint.qpos0,
                joint.damping,
                joint.armature,
                joint.stiffness,
                joint.frictionloss,
            ];
            if !(norm.is_finite() && norm > 0.0)
                || anchor.iter().chain(numbers.iter()).any(|v| !v.is_finite())
            {
                return Err(fail(format!(
                    "{} has a non-finite or zero axis, anchor, ref, damping, armature, \
                     stiffness or frictionloss",
                    joint_label(j)
                )));
            }
            if joint.damping < 0.0 || joint.armature < 0.0 {
                return Err(fail(format!(
                    "{} has negative damping or armature",
                    joint_label(j)
                )));
            }
            bodies[body].joint = Some(j);
            joints.push(joint);
        }
        if joints.is_empty() {
            return Err(fail("the model has no joints: nothing to drive".into()));
        }

        // Motors: one plain torque motor per joint.
        let clamp = !model.disabled(DisableFlag::Clampctrl);
        let mut by_joint: Vec<Option<Actuator>> = vec![None; joints.len()];
        for a in 0..model.nu() {
            let not_motor = |why: &str| {
                fail(format!(
                    "{} is not a plain torque motor on a joint ({why}); use <motor joint=...>",
                    act_label(a)
                ))
            };
            if model.actuator_trntype()[a] != Model::TRN_JOINT {
                return Err(not_motor("its transmission is not a joint"));
            }
            if model.actuator_dyntype()[a] != Model::DYN_NONE {
                return Err(not_motor("it has activation dynamics"));
            }
            if model.actuator_gaintype()[a] != Model::GAIN_FIXED
                || model.actuator_gainprm()[a][0] != 1.0
            {
                return Err(not_motor("its gain is not fixed at 1"));
            }
            if model.actuator_biastype()[a] != Model::BIAS_NONE {
                return Err(not_motor("it has a bias force"));
            }
            let j = index(model.actuator_trnid()[a][0])
                .filter(|j| *j < joints.len())
                .ok_or_else(|| not_motor("it names no joint"))?;
            let gear = model.actuator_gear()[a][0];
            if !(gear.is_finite() && gear != 0.0) {
                return Err(fail(format!(
                    "{} has gear {gear}; it must be finite and non-zero",
                    act_label(a)
                )));
            }
            if model.actuator_forcelimited()[a] != 0 {
                return Err(fail(format!(
                    "{} is forcelimited, which is not yet supported",
                    act_label(a)
                )));
            }
            let ctrl_range = if clamp && model.actuator_ctrllimited()[a] != 0 {
                let [lo, hi] = model.actuator_ctrlrange()[a];
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(fail(format!(
                        "{} has control range [{lo}, {hi}]; it must be finite and non-empty",
                        act_label(a)
                    )));
                }
                Some((lo, hi))
            } else {
                None
            };
            if let Some(first) = &by_joint[j] {
                return Err(fail(format!(
                    "joint '{}' has two motors, '{}' and {}; one motor per joint is supported",
                    joints[j].name,
                    first.name,
                    act_label(a)
                )));
            }
            by_joint[j] = Some(Actuator {
                name: display_name(model.actuator_name(a), a),
                id: a,
                joint: j,
                gear,
                ctrl_range,
            });
        }
        let mut actuators = Vec::with_capacity(joints.len());
        for (j, actuator) in by_joint.into_iter().enumerate() {
            match actuator {
                Some(actuator) => actuators.push(actuator),
                None => {
                    return Err(fail(format!(
                        "joint '{}' has no motor; every joint needs one <motor joint=...>",
                        joints[j].name
                    )))
                }
            }
        }

        Ok(Robot {
            path,
            bodies,
            joints,
            actuators,
            gravity,
            passive,
            timestep_s: dt,
            integrator: model.integrator_name(),
        })
    }

    /// Number of degrees of freedom (= joints = motors).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Index of the joint called `name` in [`Robot::joints`].
    pub fn find_joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Joint names, root to tip.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Damping D of joint `j` as it acts: 0 when passive forces are disabled.
    pub fn effective_damping(&self, j: usize) -> f64 {
        if self.passive {
            self.joints[j].damping
        } else {
            0.0
        }
    }

    /// Refuses what the analytic model cannot mirror: joint springs, friction loss, limits,
    /// possible contacts and fluid forces. `Err` names the element and the file. Elements that
    /// a disable flag switches off (passive forces, friction loss, limits, contacts, the whole
    /// constraint solver) are accepted, and so are geom pairs MuJoCo never collides
    /// ([`Robot::constraints`]). What the analytic plant and `smfel check` need; the chain
    /// model as a belief or for τ* needs only [`Robot::check_smooth`].
    pub fn check_analytic(&self, model: &Model) -> Result<(), ModelError> {
        self.check_smooth(model)?;
        match self.constraints(model).into_iter().next() {
            Some(c) => Err(ModelError::Unsupported {
                path: self.path.clone(),
                reason: format!("{} (the analytic model cannot mirror it)", c.reason()),
            }),
            None => Ok(()),
        }
    }

    /// Refuses the smooth forces the chain model leaves out, which change the dynamics at
    /// every state: joint springs and fluid forces. The engine's constraints
    /// ([`Robot::constraints`]: friction loss, bounded by `frictionloss` N m against the
    /// motion; limits and contacts, only where they are hit) are left out of the chain model
    /// and named wherever that matters.
    pub fn check_smooth(&self, model: &Model) -> Result<(), ModelError> {
        let fail = |reason: String| ModelError::Unsupported {
            path: self.path.clone(),
            reason: format!("{reason} (the analytic model cannot mirror it)"),
        };
        for joint in &self.joints {
            if self.passive && joint.stiffness != 0.0 {
                return Err(fail(format!(
                    "joint '{}' has stiffness {} N m/rad",
                    joint.name, joint.stiffness
                )));
            }
        }
        if self.passive && (model.viscosity() != 0.0 || model.density() != 0.0) {
            return Err(fail(format!(
                "fluid forces are on (viscosity {}, density {})",
                model.viscosity(),
                model.density()
            )));
        }
        Ok(())
    }

    /// The engine's constraints that the chain model ignores and that can act on this arm:
    /// joint friction loss (unless the frictionloss flag is disabled), the joint limits MuJoCo
    /// enforces, the explicit contact pairs, and every geom pair
    /// MuJoCo's collision filter lets through (compatible contype/conaffinity, on two bodies
    /// not welded together, not a parent–child pair while `filterparent` is on — MuJoCo's
    /// default, the world body excepted —, not excluded by `<contact><exclude>`, one of them
    /// moving). Empty when the constraint flag is disabled (each kind with its own flag).
    pub fn constraints(&self, model: &Model) -> Vec<Constraint> {
        let mut out = Vec::new();
        if model.disabled(DisableFlag::Constraint) {
            return out;
        }
        if !model.disabled(DisableFlag::Frictionloss) {
            for joint in self.joints.iter().filter(|j| j.frictionloss != 0.0) {
                out.push(Constraint::Frictionloss {
                    joint: joint.name.clone(),
                    nm: joint.frictionloss,
                });
            }
        }
        if !model.disabled(DisableFlag::Limit) {
            let ranges = model.jnt_range();
            for joint in self.joints.iter().filter(|j| j.limited) {
                let [lo, hi] = ranges.get(joint.id).copied().unwrap_or([0.0, 0.0]);
                out.push(Constraint::Limit {
                    joint: joint.name.clone(),
                    range: (lo, hi),
                });
            }
        }
        if model.disabled(DisableFlag::Contact) {
            return out;
        }
        if model.npair() > 0 {
            out.push(Constraint::Pairs(model.npair()));
        }
        let mut moving = vec![false; model.nbody()];
        for b in &self.bodies {
            if let Some(m) = moving.get_mut(b.id) {
                *m = true;
            }
        }
        let (ct, ca, gb) = (
            model.geom_contype(),
            model.geom_conaffinity(),
            model.geom_bodyid(),
        );
        let (weld, parent) = (model.body_weldid(), model.body_parentid());
        let weld_of = |b: usize| weld.get(b).and_then(|&w| index(w)).unwrap_or(0);
        let weld_parent = |w: usize| weld_of(parent.get(w).and_then(|&p| index(p)).unwrap_or(0));
        let filterparent = !model.disabled(DisableFlag::Filterparent);
        let excluded: Vec<(usize, usize)> = model
            .exclude_signature()
            .iter()
            .map(|&s| (((s >> 16) - 1) as usize, ((s & 0xFFFF) - 1) as usize))
            .collect();
        let body = |g: usize| index(gb[g]).unwrap_or(0);
        for g1 in 0..model.ngeom() {
            for g2 in g1 + 1..model.ngeom() {
                let (b1, b2) = (body(g1), body(g2));
                let compatible = ct[g1] & ca[g2] != 0 || ct[g2] & ca[g1] != 0;
                let can_move = moving.get(b1).copied().unwrap_or(false)
                    || moving.get(b2).copied().unwrap_or(false);
                let (w1, w2) = (weld_of(b1), weld_of(b2));
                // MuJoCo 2.2.2's filterBodyPair: one weld body, or a weld parent and child
                // (neither the world) with the filter on.
                let same_weld = w1 == w2;
                let parent_child = filterparent
                    && w1 != 0
                    && w2 != 0
                    && (w1 == weld_parent(w2) || w2 == weld_parent(w1));
                let is_excluded = excluded
                    .iter()
                    .any(|&(x, y)| (x, y) == (b1, b2) || (x, y) == (b2, b1));
                if compatible && can_move && !same_weld && !parent_child && !is_excluded {
                    out.push(Constraint::Contact {
                        geoms: [
                            label("geom", model.geom_name(g1), g1),
                            label("geom", model.geom_name(g2), g2),
                        ],
                        bodies: [
                            label("body", model.body_name(b1), b1),
                            label("body", model.body_name(b2), b2),
                        ],
                    });
                }
            }
        }
        out
    }
}

/// An engine constraint the chain model leaves out ([`Robot::constraints`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Constraint {
    /// A joint with friction loss: a dry friction of at most `nm` N m against its motion,
    /// which the engine's solver applies whenever the joint moves or is pushed.
    Frictionloss {
        /// The joint's name.
        joint: String,
        /// Its `frictionloss` (N m).
        nm: f64,
    },
    /// A joint whose range MuJoCo enforces.
    Limit {
        /// The joint's name.
        joint: String,
        /// Its range (rad).
        range: (f64, f64),
    },
    /// `<contact><pair>` elements (their number).
    Pairs(usize),
    /// Two geoms MuJoCo's collision filter lets collide.
    Contact {
        /// `geom 'name'` (or `geom #id`) of each.
        geoms: [String; 2],
        /// `body 'name'` of each.
        bodies: [String; 2],
    },
}

impl Constraint {
    /// One line naming the element, and the fix for a contact.
    pub fn reason(&self) -> String {
        match self {
            Constraint::Frictionloss { joint, nm } => format!(
                "joint '{joint}' has frictionloss {nm} N m; friction loss is a constraint of \
                 the engine's solver"
            ),
            Constraint::Limit { joint, .. } => {
                format!("joint '{joint}' is limited; limits are constraints of the engine's solver")
            }
            Constraint::Pairs(_) => {
                "the model declares explicit contact pairs (<contact><pair>)".into()
            }
            Constraint::Contact { geoms, bodies } => format!(
                "{} ({}) and {} ({}) may collide (contype/conaffinity, not parent and child, \
                 not excluded); set contype=\"0\" conaffinity=\"0\", exclude the bodies \
                 (<contact><exclude>) or disable contacts",
                geoms[0], bodies[0], geoms[1], bodies[1]
            ),
        }
    }

    /// A short name: `joint 'j' limits`, `contact pairs`, `geom 'a' / geom 'b'`.
    pub fn short(&self) -> String {
        match self {
            Constraint::Frictionloss { joint, nm } => {
                format!("joint '{joint}' frictionloss {nm} N m")
            }
            Constraint::Limit { joint, .. } => format!("joint '{joint}' limits"),
            Constraint::Pairs(n) => format!("{n} <contact><pair>"),
            Constraint::Contact { geoms, .. } => format!("{} / {}", geoms[0], geoms[1]),
        }
    }
}
