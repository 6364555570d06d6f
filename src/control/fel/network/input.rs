//! What feeds a joint's network: the [`Input`] signals of `nn.inputs`, their factors
//! (`nn.input_scale`), and the [`InputMap`] that writes X from a [`ControlInput`].

use nalgebra::DMatrix;

use crate::control::ControlInput;

/// A signal that can feed a joint's network (the bias 1 is always appended).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// Tracking error e_j (rad).
    E,
    /// Tracking-error rate ė_j (rad/s).
    De,
    /// Desired angle q_des_j (rad).
    QDes,
    /// Desired velocity q̇_des_j (rad/s).
    DqDes,
    /// Measured angle q_j (rad).
    Q,
    /// Measured velocity q̇_j (rad/s).
    Dq,
    /// Desired acceleration q̈_des_j (rad/s²).
    DdqDes,
    /// Every joint's desired angle q_des_1 … q_des_N (rad): N signals, joint 1 first. Joint j's
    /// torque depends on every joint's motion, which joint j's own signals cannot represent.
    ArmQDes,
    /// Every joint's desired velocity q̇_des_1 … q̇_des_N (rad/s): N signals.
    ArmDqDes,
    /// Every joint's desired acceleration q̈_des_1 … q̈_des_N (rad/s²): N signals.
    ArmDdqDes,
}

impl Input {
    /// The value of this signal for joint `j` (for a whole-arm input, joint `j`'s entry).
    #[inline]
    pub fn value(self, input: &ControlInput, j: usize) -> f64 {
        match self {
            Input::E => input.e[j],
            Input::De => input.de[j],
            Input::QDes | Input::ArmQDes => input.q_des[j],
            Input::DqDes | Input::ArmDqDes => input.dq_des[j],
            Input::Q => input.q[j],
            Input::Dq => input.dq[j],
            Input::DdqDes | Input::ArmDdqDes => input.ddq_des[j],
        }
    }

    /// Whether the input is every joint's signal (`arm_*`) rather than the joint's own.
    pub fn is_arm(self) -> bool {
        matches!(self, Input::ArmQDes | Input::ArmDqDes | Input::ArmDdqDes)
    }

    /// The number of signals the input gives a network on an arm of `dof` joints.
    pub fn width(self, dof: usize) -> usize {
        if self.is_arm() {
            dof
        } else {
            1
        }
    }

    /// The config's name of the input (`"e"`, `"arm_q_des"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Input::E => "e",
            Input::De => "de",
            Input::QDes => "q_des",
            Input::DqDes => "dq_des",
            Input::Q => "q",
            Input::Dq => "dq",
            Input::DdqDes => "ddq_des",
            Input::ArmQDes => "arm_q_des",
            Input::ArmDqDes => "arm_dq_des",
            Input::ArmDdqDes => "arm_ddq_des",
        }
    }
}

/// `nn.input_scale`: the factor each input of `nn.inputs` is multiplied by before it enters a
/// network. "auto" (the default) leaves e, de, q_des, dq_des, q, dq as they are and scales the
/// desired-trajectory inputs ddq_des and arm_* by their joint's range in the reference, so that
/// rad, rad/s and rad/s² enter in comparable units
/// ([`crate::trajectory::AnyReference::input_map`]); a list gives one factor per input.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum InputScale {
    /// From the reference's range (new inputs), 1 (today's inputs).
    #[default]
    Auto,
    /// One factor per entry of `nn.inputs`, applied to every signal it expands to.
    Each(Vec<f64>),
}

impl InputScale {
    /// Whether it is the default "auto" (which the summary's config leaves out).
    pub fn is_auto(&self) -> bool {
        *self == InputScale::Auto
    }
}

impl serde::Serialize for InputScale {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            InputScale::Auto => s.serialize_str("auto"),
            InputScale::Each(v) => v.serialize(s),
        }
    }
}

impl<'de> serde::Deserialize<'de> for InputScale {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{self, SeqAccess, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = InputScale;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"auto\" or a list of one number per entry of nn.inputs")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<InputScale, E> {
                match v {
                    "auto" => Ok(InputScale::Auto),
                    _ => Err(de::Error::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<InputScale, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    if values.len() >= 1000 {
                        return Err(de::Error::custom("more than 1000 values"));
                    }
                    values.push(v);
                }
                Ok(InputScale::Each(values))
            }
        }
        d.deserialize_any(V)
    }
}

/// One signal of a network's input vector: which [`Input`] it comes from, and for a whole-arm
/// input which joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    /// The input it expands from.
    pub input: Input,
    /// Its index in `nn.inputs`.
    pub index: usize,
    /// The joint whose signal it is for a whole-arm input; `None` for the network's own joint.
    pub joint: Option<usize>,
}

/// The inputs of every joint's network expanded into signals (a whole-arm input to one signal
/// per joint), with a factor per joint and signal: what writes X from a [`ControlInput`]. Sized
/// once; writing allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct InputMap {
    slots: Vec<Slot>,
    /// dof × slots: the factor of signal k in joint j's network.
    scale: DMatrix<f64>,
}

impl InputMap {
    /// `inputs` expanded for an arm of `dof` joints, every factor 1.
    pub fn new(inputs: &[Input], dof: usize) -> Self {
        let mut slots = Vec::new();
        for (index, &input) in inputs.iter().enumerate() {
            if input.is_arm() {
                slots.extend((0..dof).map(|k| Slot {
                    input,
                    index,
                    joint: Some(k),
                }));
            } else {
                slots.push(Slot {
                    input,
                    index,
                    joint: None,
                });
            }
        }
        let scale = DMatrix::from_element(dof, slots.len(), 1.0);
        InputMap { slots, scale }
    }

    /// The same map with the factor `factor(j, index, joint)` for every joint j's network and
    /// signal (`index` in `nn.inputs`, `joint` the signal's joint for a whole-arm input).
    pub fn with_scale(mut self, factor: impl Fn(usize, usize, Option<usize>) -> f64) -> Self {
        for j in 0..self.scale.nrows() {
            for (k, slot) in self.slots.iter().enumerate() {
                self.scale[(j, k)] = factor(j, slot.index, slot.joint);
            }
        }
        self
    }

    /// Number of signals of each network (the bias not counted).
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are no signals.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The signals, in the order they enter X.
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// The factors, joints × signals.
    pub fn scale(&self) -> &DMatrix<f64> {
        &self.scale
    }

    /// Writes joint `j`'s signals into `x` (one per slot): x_k = factor_jk · signal_k.
    ///
    /// # Panics
    /// If `x` has another length than [`InputMap::len`].
    #[inline]
    pub fn write(&self, input: &ControlInput, j: usize, x: &mut [f64]) {
        assert_eq!(x.len(), self.slots.len(), "InputMap::write: signal count");
        for (k, (slot, x)) in self.slots.iter().zip(x.iter_mut()).enumerate() {
            *x = self.scale[(j, k)] * slot.input.value(input, slot.joint.unwrap_or(j));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_arm_inputs_expand_per_joint_and_scale() {
        let inputs = [Input::E, Input::ArmQDes, Input::DdqDes];
        let map = InputMap::new(&inputs, 3)
            .with_scale(|j, i, k| (10 * j + 100 * i) as f64 + k.map_or(0.5, |k| k as f64));
        assert_eq!(map.len(), 5);
        let mut input = ControlInput::new(3, 1e-3);
        input.e.copy_from_slice(&[1.0, 2.0, 3.0]);
        input.q_des.copy_from_slice(&[-1.0, -2.0, -3.0]);
        input.ddq_des.copy_from_slice(&[7.0, 8.0, 9.0]);
        let mut x = [0.0; 5];
        map.write(&input, 1, &mut x);
        // Joint 2's network (j = 1): its own e, every joint's q_des, its own q̈_des.
        assert_eq!(
            x,
            [10.5 * 2.0, -110.0, -111.0 * 2.0, -112.0 * 3.0, 210.5 * 8.0]
        );
        // Unscaled, the values themselves (today's inputs keep their arithmetic).
        let plain = InputMap::new(&[Input::E, Input::De], 3);
        let mut x = [0.0; 2];
        input.de[2] = -0.25;
        plain.write(&input, 2, &mut x);
        assert_eq!(x, [3.0, -0.25]);
    }

    #[test]
    fn input_scale_reads_auto_or_a_list() {
        let auto: InputScale = serde_json::from_str("\"auto\"").unwrap();
        assert_eq!(auto, InputScale::Auto);
        let list: InputScale = serde_json::from_str("[1, 0.5]").unwrap();
        assert_eq!(list, InputScale::Each(vec![1.0, 0.5]));
        assert!(serde_json::from_str::<InputScale>("\"big\"").is_err());
        assert_eq!(serde_json::to_string(&list).unwrap(), "[1.0,0.5]");
    }
}
