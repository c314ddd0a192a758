//! SRDF reference poses → configurations: the `<group_state>` elements of a Semantic Robot
//! Description (`standing`, `half_sitting`, …), read as Pinocchio's
//! `loadReferenceConfigurations` reads them. Joints the state does not name stay at the
//! neutral configuration; values are per joint in Pinocchio's layout, converted to gendyn's:
//! a continuous joint gives one angle (or `cos, sin`), a planar joint `x, y, θ` (or
//! `x, y, cos θ, sin θ`), a free-flyer `x, y, z, qx, qy, qz, qw`, a spherical joint its
//! quaternion (unit to 1e-6, then normalised).

use super::{JointKind, Model};
use crate::configuration::{neutral, QUATERNION_NORM_TOLERANCE};
use crate::error::ModelError;
use std::path::Path;

/// `(state name, [(joint name, values)])` of every `<group_state>`, in document order.
type GroupStates = Vec<(String, Vec<(String, Vec<f64>)>)>;

fn group_states(srdf: &str, file: &Path) -> Result<GroupStates, ModelError> {
    let parse = |reason: String| ModelError::Parse {
        file: file.to_path_buf(),
        reason,
    };
    super::xml_scan::check_structure(srdf).map_err(parse)?;
    let root: xml::Element = srdf
        .parse()
        .map_err(|e: xml::BuilderError| parse(e.to_string()))?;
    if root.name != "robot" {
        return Err(parse(format!(
            "the root element is <{}>, expected <robot>",
            root.name
        )));
    }
    let mut states = Vec::new();
    for gs in root.get_children("group_state", None) {
        let name = gs
            .get_attribute("name", None)
            .unwrap_or_default()
            .to_string();
        let mut joints = Vec::new();
        for j in gs.get_children("joint", None) {
            let joint = j
                .get_attribute("name", None)
                .unwrap_or_default()
                .to_string();
            let text = j.get_attribute("value", None).unwrap_or_default();
            let values: Result<Vec<f64>, _> = text.split_whitespace().map(str::parse).collect();
            let values = values.map_err(|_| ModelError::Invalid {
                file: file.to_path_buf(),
                element: format!("group_state \"{name}\" joint \"{joint}\""),
                reason: format!("value `{text}` is not a list of numbers"),
            })?;
            joints.push((joint, values));
        }
        states.push((name, joints));
    }
    Ok(states)
}

impl Model {
    /// The names of an SRDF's reference poses (`<group_state name>`); `file` names it in
    /// errors.
    pub fn srdf_state_names(srdf: &str, file: impl AsRef<Path>) -> Result<Vec<String>, ModelError> {
        Ok(group_states(srdf, file.as_ref())?
            .into_iter()
            .map(|(n, _)| n)
            .collect())
    }

    /// The configuration (`nq` entries, gendyn's layout) of the SRDF reference pose `state`
    /// (see the [module docs](self)). Errs naming the state and joint: an unknown state or
    /// joint, a wrong number of values, a non-finite value, a quaternion that is not unit.
    pub fn srdf_configuration(
        &self,
        srdf: &str,
        file: impl AsRef<Path>,
        state: &str,
    ) -> Result<Vec<f64>, ModelError> {
        let file = file.as_ref();
        let states = group_states(srdf, file)?;
        let Some((_, joints)) = states.iter().find(|(n, _)| n == state) else {
            let names: Vec<&str> = states.iter().map(|(n, _)| n.as_str()).collect();
            return Err(ModelError::Invalid {
                file: file.to_path_buf(),
                element: format!("group_state \"{state}\""),
                reason: format!("no such reference pose; the file has: {}", names.join(", ")),
            });
        };
        let mut q = neutral(self);
        for (name, values) in joints {
            let invalid = |reason: String| ModelError::Invalid {
                file: file.to_path_buf(),
                element: format!("group_state \"{state}\" joint \"{name}\""),
                reason,
            };
            let Some(i) = self.joint_index(name) else {
                return Err(invalid("the model has no such moving joint".into()));
            };
            if values.iter().any(|x| !x.is_finite()) {
                return Err(invalid("has a non-finite value".into()));
            }
            let j = &self.joints[i];
            let k = j.idx_q;
            let v = values.as_slice();
            let count = |expected: &str| {
                invalid(format!(
                    "{} values for a {} joint, expected {expected}",
                    v.len(),
                    j.kind.urdf_name()
                ))
            };
            match (j.kind, v.len()) {
                (JointKind::Revolute | JointKind::Prismatic, 1) => q[k] = v[0],
                (JointKind::Revolute | JointKind::Prismatic, _) => return Err(count("1")),
                (JointKind::Continuous, 1) => q[k] = v[0],
                (JointKind::Continuous, 2) => q[k] = v[1].atan2(v[0]),
                (JointKind::Continuous, _) => return Err(count("1 (angle) or 2 (cos, sin)")),
                (JointKind::Planar, 3) => q[k..k + 3].copy_from_slice(v),
                (JointKind::Planar, 4) => {
                    q[k..k + 2].copy_from_slice(&v[..2]);
                    q[k + 2] = v[3].atan2(v[2]);
                }
                (JointKind::Planar, _) => return Err(count("3 (x, y, θ) or 4 (x, y, cos, sin)")),
                (JointKind::Spherical | JointKind::FreeFlyer, n) if n == j.nq() => {
                    let o = j.kind.quaternion_offset().unwrap_or(0);
                    let quat = &v[o..o + 4];
                    let norm = quat.iter().map(|a| a * a).sum::<f64>().sqrt();
                    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                        return Err(invalid(format!("its quaternion has norm {norm}, not 1")));
                    }
                    q[k..k + n].copy_from_slice(v);
                    q[k + o..k + o + 4].iter_mut().for_each(|a| *a /= norm);
                }
                (JointKind::Spherical, _) => return Err(count("4 (qx, qy, qz, qw)")),
                (JointKind::FreeFlyer, _) => {
                    return Err(count("7 (x, y, z, qx, qy, qz, qw)"));
                }
            }
        }
        Ok(q)
    }
}
