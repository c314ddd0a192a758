//! URDF → [`Model`]. The only module that knows the URDF format (SRDF poses: `srdf.rs`).
//!
//! Conventions (docs/theory.md §1): `rpy` is `R = Rz(yaw)·Ry(pitch)·Rx(roll)`; inertial origins
//! may be rotated (the tensor is rotated into the link frame); joint axes are normalised
//! and a zero axis on a moving joint is an error (a fixed joint's axis is ignored); fixed
//! joints are merged into their parent body; negative masses are rejected; zero or
//! semi-definite inertia tensors are accepted, indefinite ones within [`INERTIA_TOLERANCE`]
//! used as given with a warning and beyond it rejected (or, with
//! [`UrdfOptions::repair_inertia`], replaced by the nearest positive semi-definite tensor,
//! warned); a tensor violating the triangle inequality is a warning. Numeric attributes are
//! checked before the parser reads them, so their errors name element and attribute. A `floating` joint is a free-flyer; a `planar` joint moves
//! in its frame's x–y plane (Pinocchio ignores the URDF axis, so any axis but `0 0 1` is
//! rejected rather than silently misread); URDF's `spherical` type is not in the URDF
//! specification and is rejected (make a joint spherical with [`Model::set_spherical`]).

use super::{
    Body, Frame, Joint, JointKind, JointLimits, Mimic, Model, Root, DEFAULT_GRAVITY,
    ROOT_JOINT_NAME, UNIVERSE_NAME,
};
use crate::error::ModelError;
use crate::spatial::{Inertia, Mat3, Transform, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// Constants this close to 0 or ±1 in joint origins are snapped to exactly 0 or ±1
/// (`cos(π/2)` is 6.1e-17, not 0), so generated code sees the structural zeros.
pub const SNAP_TOLERANCE: f64 = 1e-15;

impl Model {
    /// Load a URDF file, its root link welded to the world.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        Model::from_urdf_file_with_root(path, Root::Fixed)
    }

    /// Load a URDF file with its root link attached to the world as `root` says (e.g.
    /// [`Root::FreeFlyer`] for a legged robot).
    pub fn from_urdf_file_with_root(
        path: impl AsRef<Path>,
        root: Root,
    ) -> Result<Model, ModelError> {
        Model::from_urdf_file_with_options(path, root, UrdfOptions::default())
    }

    /// Load a URDF from a string, root welded to the world; `file` names it in error
    /// messages.
    pub fn from_urdf_str(xml: &str, file: impl AsRef<Path>) -> Result<Model, ModelError> {
        Model::from_urdf_str_with_root(xml, file, Root::Fixed)
    }

    /// Load a URDF from a string with the given root attachment; `file` names it in error
    /// messages.
    pub fn from_urdf_str_with_root(
        xml: &str,
        file: impl AsRef<Path>,
        root: Root,
    ) -> Result<Model, ModelError> {
        Model::from_urdf_str_with_options(xml, file, root, UrdfOptions::default())
    }

    /// Load a URDF file with the given root attachment and loader options (e.g.
    /// [`UrdfOptions::repair_inertia`]).
    pub fn from_urdf_file_with_options(
        path: impl AsRef<Path>,
        root: Root,
        options: UrdfOptions,
    ) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let xml = crate::text_file::read_bounded(path).map_err(|source| ModelError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Model::from_urdf_str_with_options(&xml, path, root, options)
    }

    /// Load a URDF from a string with the given root attachment and loader options; `file`
    /// names it in error messages.
    pub fn from_urdf_str_with_options(
        xml: &str,
        file: impl AsRef<Path>,
        root: Root,
        options: UrdfOptions,
    ) -> Result<Model, ModelError> {
        let file = file.as_ref().to_path_buf();
        let parse_error = |reason: String| ModelError::Parse {
            file: file.clone(),
            reason,
        };
        super::xml_scan::check_structure(xml).map_err(parse_error)?;
        let dynamics_only = strip_geometry(xml, &file)?;
        let robot =
            urdf_rs::read_from_string(&dynamics_only).map_err(|e| parse_error(e.to_string()))?;
        build(&robot, &file, root, options)
    }
}

/// Remove what dynamics does not read — `<visual>`, `<collision>` and `<material>`, and a
/// joint's `<calibration>` and `<safety_controller>` — so that malformed geometry (a
/// `<texture/>` without a file, a mesh we never load) or a calibration we never use cannot
/// reject a model whose kinematics and inertias are fine; check the numbers dynamics does
/// read and the structure around them ([`check_elements`]) so their errors name the element
/// and attribute.
fn strip_geometry(text: &str, file: &Path) -> Result<String, ModelError> {
    let parse_error = |reason: String| ModelError::Parse {
        file: file.to_path_buf(),
        reason,
    };
    if text.trim().is_empty() {
        return Err(parse_error("the file is empty".into()));
    }
    let mut root: xml::Element = text.parse().map_err(|e: xml::BuilderError| {
        let message = e.to_string();
        parse_error(if message == "No elements found" {
            "the file has no XML element (a URDF is one <robot> element)".into()
        } else {
            message
        })
    })?;
    if root.name != "robot" {
        return Err(parse_error(format!(
            "the root element is <{}>, expected <robot>",
            root.name
        )));
    }
    check_elements(&root).map_err(|(element, reason)| ModelError::Invalid {
        file: file.to_path_buf(),
        element,
        reason,
    })?;
    root.children
        .retain(|c| !matches!(c, xml::Xml::ElementNode(e) if e.name == "material"));
    for child in &mut root.children {
        if let xml::Xml::ElementNode(element) = child {
            let unread: &[&str] = match element.name.as_str() {
                "link" => &["visual", "collision"],
                "joint" => &["calibration", "safety_controller"],
                _ => &[],
            };
            element.children.retain(
                |c| !matches!(c, xml::Xml::ElementNode(e) if unread.contains(&e.name.as_str())),
            );
        }
    }
    Ok(root.to_string())
}

/// The numeric attributes dynamics reads, per element: `(element, [(attribute, numbers
/// it holds, required)])`.
type NumericAttributes = [(&'static str, &'static [(&'static str, usize, bool)])];

const INERTIAL_NUMBERS: &NumericAttributes = &[
    ("origin", &[("xyz", 3, false), ("rpy", 3, false)]),
    ("mass", &[("value", 1, true)]),
    (
        "inertia",
        &[
            ("ixx", 1, true),
            ("ixy", 1, true),
            ("ixz", 1, true),
            ("iyy", 1, true),
            ("iyz", 1, true),
            ("izz", 1, true),
        ],
    ),
];

const JOINT_NUMBERS: &NumericAttributes = &[
    ("origin", &[("xyz", 3, false), ("rpy", 3, false)]),
    // An `<axis>` element without `xyz` has no axis (the URDF default applies only when
    // the element is absent).
    ("axis", &[("xyz", 3, true)]),
    (
        "limit",
        &[
            ("lower", 1, false),
            ("upper", 1, false),
            ("effort", 1, false),
            ("velocity", 1, true),
        ],
    ),
    ("dynamics", &[("damping", 1, false), ("friction", 1, false)]),
    ("mimic", &[("multiplier", 1, false), ("offset", 1, false)]),
];

/// The joint `type` values the URDF parser reads (`spherical` is refused later, with the way
/// to a ball joint: `Model::set_spherical`).
pub const URDF_JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// `Err` naming the first of `children` that `parent` has more than once (the URDF parser
/// said only "duplicate field").
fn at_most_once(
    owner: &str,
    parent: &xml::Element,
    children: &[&str],
) -> Result<(), (String, String)> {
    for child in children {
        if parent.get_children(child, None).nth(1).is_some() {
            return Err((owner.to_string(), format!("<{child}> given more than once")));
        }
    }
    Ok(())
}

/// Check the structure the URDF parser would report without saying where (a missing
/// `name`, `type`, `<parent>` or `<child>`, an element given twice) and every numeric
/// attribute dynamics reads (it reports
/// "invalid float literal" without saying where, and reads `xyz="0 abc 0 0"` as three
/// numbers), before the parser does. `Err` is `(element, reason)`, e.g. `link "l2"
/// <inertial> <mass value="abc">` and ``"`abc` is not a number"``.
fn check_elements(root: &xml::Element) -> Result<(), (String, String)> {
    let named = |e: &xml::Element| {
        format!(
            "{} \"{}\"",
            e.name,
            e.get_attribute("name", None).unwrap_or("")
        )
    };
    let check = |owner: String, parent: &xml::Element, table: &NumericAttributes| {
        for (child_name, attributes) in table {
            for child in parent.get_children(child_name, None) {
                for &(attribute, count, required) in *attributes {
                    let at =
                        |value: &str| format!("{owner} <{child_name} {attribute}=\"{value}\">");
                    let Some(value) = child.get_attribute(attribute, None) else {
                        if required {
                            return Err((
                                format!("{owner} <{child_name}>"),
                                format!("missing `{attribute}`"),
                            ));
                        }
                        continue;
                    };
                    let words: Vec<&str> = value.split_whitespace().collect();
                    if let Some(bad) = words.iter().find(|w| w.parse::<f64>().is_err()) {
                        return Err((at(value), format!("`{bad}` is not a number")));
                    }
                    if words.len() != count {
                        let expected = if count == 1 {
                            "one number".to_string()
                        } else {
                            format!("{count} numbers")
                        };
                        return Err((
                            at(value),
                            format!("expected {expected}, got {}", words.len()),
                        ));
                    }
                }
            }
        }
        Ok(())
    };
    for (k, link) in root.get_children("link", None).enumerate() {
        if link.get_attribute("name", None).is_none() {
            return Err((format!("<link> number {}", k + 1), "missing `name`".into()));
        }
        at_most_once(&named(link), link, &["inertial"])?;
        for inertial in link.get_children("inertial", None) {
            let owner = format!("{} <inertial>", named(link));
            at_most_once(&owner, inertial, &["origin", "mass", "inertia"])?;
            for required in ["mass", "inertia"] {
                if inertial.get_child(required, None).is_none() {
                    return Err((owner, format!("missing <{required}>")));
                }
            }
            check(owner, inertial, INERTIAL_NUMBERS)?;
        }
    }
    for (k, joint) in root.get_children("joint", None).enumerate() {
        if joint.get_attribute("name", None).is_none() {
            return Err((format!("<joint> number {}", k + 1), "missing `name`".into()));
        }
        let owner = named(joint);
        match joint.get_attribute("type", None) {
            None => {
                return Err((
                    owner,
                    format!("missing `type` (one of {})", URDF_JOINT_TYPES.join(", ")),
                ))
            }
            Some(t) if !URDF_JOINT_TYPES.contains(&t) => {
                return Err((
                    owner,
                    format!("type \"{t}\" is not one of {}", URDF_JOINT_TYPES.join(", ")),
                ))
            }
            Some(_) => {}
        }
        at_most_once(
            &owner,
            joint,
            &[
                "parent", "child", "origin", "axis", "limit", "dynamics", "mimic",
            ],
        )?;
        for required in ["parent", "child"] {
            match joint.get_child(required, None) {
                None => return Err((owner, format!("missing <{required}>"))),
                Some(e) if e.get_attribute("link", None).is_none() => {
                    return Err((format!("{owner} <{required}>"), "missing `link`".into()))
                }
                Some(_) => {}
            }
        }
        if let Some(mimic) = joint.get_child("mimic", None) {
            if mimic.get_attribute("joint", None).is_none() {
                return Err((
                    format!("{owner} <mimic>"),
                    "missing `joint` (the joint it follows)".into(),
                ));
            }
        }
        check(owner, joint, JOINT_NUMBERS)?;
    }
    Ok(())
}

/// How far below zero (kg·m²) an eigenvalue of a link's inertia tensor may be for the
/// loader to use the tensor as given, with a warning: CAD exports round small tensors
/// (Tiago's antenna links: −3.5e-8), and Pinocchio accepts them.
pub const INERTIA_TOLERANCE: f64 = 1e-7;

/// Options of the URDF loader for what real files get slightly wrong.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UrdfOptions {
    /// Replace an inertia tensor that is indefinite beyond [`INERTIA_TOLERANCE`] by the
    /// nearest positive semi-definite tensor (negative eigenvalues set to zero), with a
    /// warning, instead of rejecting the file.
    pub repair_inertia: bool,
}

/// What to do with an indefinite inertia tensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Indefinite {
    /// Reject it (API edits: the caller chose the numbers).
    Reject,
    /// Use it within [`INERTIA_TOLERANCE`] (warned), reject beyond.
    Tolerate,
    /// Use it within the tolerance, repair it beyond (warned either way).
    Repair,
}

/// Check inertial parameters (mass, centre of mass and the tensor about it, all in the link
/// frame) and build the inertia. `Err` carries the reason.
pub(crate) fn checked_inertia(
    mass: f64,
    com: [f64; 3],
    inertia_com: [[f64; 3]; 3],
) -> Result<Inertia<f64>, String> {
    checked_inertia_as(mass, com, inertia_com, Indefinite::Reject).map(|(i, _)| i)
}

/// [`checked_inertia`] with the treatment of indefinite tensors chosen; the second value is
/// a warning when the tensor was used within the tolerance or repaired.
fn checked_inertia_as(
    mass: f64,
    com: [f64; 3],
    inertia_com: [[f64; 3]; 3],
    indefinite: Indefinite,
) -> Result<(Inertia<f64>, Option<String>), String> {
    if !mass.is_finite() {
        return Err(format!("mass is not finite ({mass})"));
    }
    if mass < 0.0 {
        return Err(format!("negative mass {mass}"));
    }
    if com.iter().any(|x| !x.is_finite()) {
        return Err("centre of mass has a non-finite entry".into());
    }
    if inertia_com.iter().flatten().any(|x| !x.is_finite()) {
        return Err("inertia tensor has a non-finite entry".into());
    }
    let mut t = nalgebra::Matrix3::from_fn(|i, j| 0.5 * (inertia_com[i][j] + inertia_com[j][i]));
    let eigen = t.symmetric_eigen();
    let eig = eigen.eigenvalues;
    let scale = eig.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let min = eig.min();
    let mut warning = None;
    if min < -1e-9 * scale - 1e-14 {
        let eigenvalues = format!("eigenvalues {:.6e}, {:.6e}, {:.6e}", eig[0], eig[1], eig[2]);
        if indefinite != Indefinite::Reject && min >= -INERTIA_TOLERANCE {
            warning = Some(format!(
                "inertia tensor is indefinite within the tolerance of {INERTIA_TOLERANCE:e} kg·m² ({eigenvalues}); used as given"
            ));
        } else if indefinite == Indefinite::Repair {
            let clamped = eig.map(|x| x.max(0.0));
            t = eigen.eigenvectors
                * nalgebra::Matrix3::from_diagonal(&clamped)
                * eigen.eigenvectors.transpose();
            warning = Some(format!(
                "inertia tensor is not positive semi-definite ({eigenvalues}); repaired to the nearest positive semi-definite tensor (eigenvalues {:.6e}, {:.6e}, {:.6e})",
                clamped[0], clamped[1], clamped[2]
            ));
        } else {
            let hint = if indefinite == Indefinite::Tolerate {
                format!("; beyond the tolerance of {INERTIA_TOLERANCE:e} kg·m² — load with UrdfOptions::repair_inertia (CLI: --repair-inertia) to use the nearest positive semi-definite tensor")
            } else {
                String::new()
            };
            return Err(format!(
                "inertia tensor is not positive semi-definite ({eigenvalues}){hint}"
            ));
        }
    }
    Ok((
        Inertia::from_mass_com(mass, Vec3(com), &Mat3(t.into())),
        warning,
    ))
}

/// Principal moments violating `I₁ + I₂ ≥ I₃` (beyond rounding), as a warning text.
fn triangle_warning(inertia_com: &Mat3<f64>) -> Option<String> {
    let t = nalgebra::Matrix3::from_fn(|i, j| inertia_com.0[i][j]);
    let mut e: Vec<f64> = t.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| a.total_cmp(b));
    let tol = 1e-9 * e[2].abs();
    (e[0] + e[1] < e[2] - tol).then(|| {
        format!(
            "principal moments {:.4e}, {:.4e}, {:.4e} violate the triangle inequality",
            e[0], e[1], e[2]
        )
    })
}

fn finite(vals: &[f64]) -> bool {
    vals.iter().all(|x| x.is_finite())
}

fn origin_transform(pose: &urdf_rs::Pose) -> Transform<f64> {
    Transform::from_xyz_rpy(pose.xyz.0, pose.rpy.0).snapped(SNAP_TOLERANCE)
}

/// What the loader needs while it checks and flattens one URDF: the parsed file, its path
/// for errors, and the warnings collected so far.
struct Loader<'a> {
    robot: &'a urdf_rs::Robot,
    file: &'a Path,
    options: UrdfOptions,
    warnings: Vec<String>,
}

/// Link name → index in the file.
type LinkIndex<'a> = HashMap<&'a str, usize>;

/// The link graph: name → index, each link's parent joint and child joints.
struct LinkGraph<'a> {
    link_index: LinkIndex<'a>,
    parent_joint: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
}

/// The tree flattened depth-first: bodies, movable joints, link frames, and the `<mimic>`
/// relations still to resolve (joint index, relation, joint name).
struct Flattened<'a> {
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    frames: Vec<Frame>,
    pending_mimic: Vec<(usize, &'a urdf_rs::Mimic, &'a str)>,
}

fn build(
    robot: &urdf_rs::Robot,
    file: &Path,
    root_kind: Root,
    options: UrdfOptions,
) -> Result<Model, ModelError> {
    let mut loader = Loader {
        robot,
        file,
        options,
        warnings: Vec::new(),
    };
    let (link_index, link_inertia) = loader.links()?;
    let graph = loader.joints(link_index)?;
    let root = loader.root(&graph)?;
    let tree = loader.flatten(&graph, &link_inertia, root, root_kind)?;
    let mimics = loader.mimics(&tree.joints, &tree.pending_mimic)?;
    let mut model = Model {
        name: robot.name.clone(),
        bodies: tree.bodies,
        joints: tree.joints,
        frames: tree.frames,
        mimics,
        gravity: DEFAULT_GRAVITY,
        warnings: loader.warnings,
        root: root_kind,
        nq: 0,
        nv: 0,
        velocity_joint: Vec::new(),
        spans: Vec::new(),
    };
    model.index_coordinates();
    model.rebuild_body_inertias();
    Ok(model)
}

impl<'a> Loader<'a> {
    fn invalid(&self, element: String, reason: String) -> ModelError {
        ModelError::Invalid {
            file: self.file.to_path_buf(),
            element,
            reason,
        }
    }

    /// Links: unique names, valid inertials (rotated into the link frame).
    fn links(&mut self) -> Result<(LinkIndex<'a>, Vec<Inertia<f64>>), ModelError> {
        let robot = self.robot;
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        let mut link_inertia = Vec::with_capacity(robot.links.len());
        for (k, link) in robot.links.iter().enumerate() {
            let el = format!("link \"{}\"", link.name);
            if link_index.insert(link.name.as_str(), k).is_some() {
                return Err(self.invalid(el, "duplicate link name".into()));
            }
            let inl = &link.inertial;
            if !finite(&inl.origin.xyz.0) || !finite(&inl.origin.rpy.0) {
                return Err(self.invalid(el, "<inertial><origin> has a non-finite entry".into()));
            }
            let i = &inl.inertia;
            let tensor = [
                [i.ixx, i.ixy, i.ixz],
                [i.ixy, i.iyy, i.iyz],
                [i.ixz, i.iyz, i.izz],
            ];
            if !finite(&tensor.concat()) {
                return Err(self.invalid(el, "<inertia> has a non-finite entry".into()));
            }
            // Rotate the tensor from the inertial frame into the link frame.
            let r = Transform::from_xyz_rpy(inl.origin.xyz.0, inl.origin.rpy.0).rot;
            let tensor_link = Mat3(tensor).congruence_sym(&r);
            let indefinite = if self.options.repair_inertia {
                Indefinite::Repair
            } else {
                Indefinite::Tolerate
            };
            let (inertia, warning) =
                checked_inertia_as(inl.mass.value, inl.origin.xyz.0, tensor_link.0, indefinite)
                    .map_err(|reason| {
                        self.invalid(format!("link \"{}\" <inertial>", link.name), reason)
                    })?;
            if let Some(w) = warning {
                self.warnings.push(format!("link \"{}\": {w}", link.name));
            }
            if let Some(w) = triangle_warning(&Mat3(tensor)) {
                self.warnings.push(format!("link \"{}\": {w}", link.name));
            }
            link_inertia.push(inertia);
        }
        Ok((link_index, link_inertia))
    }

    /// Joints: unique names, known links, at most one parent per link, supported types,
    /// finite origins.
    fn joints(&self, link_index: LinkIndex<'a>) -> Result<LinkGraph<'a>, ModelError> {
        let robot = self.robot;
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (k, j) in robot.joints.iter().enumerate() {
            let el = format!("joint \"{}\"", j.name);
            if joint_names.insert(j.name.as_str(), k).is_some() {
                return Err(self.invalid(el, "duplicate joint name".into()));
            }
            let Some(&p) = link_index.get(j.parent.link.as_str()) else {
                return Err(self.invalid(el, format!("unknown parent link \"{}\"", j.parent.link)));
            };
            let Some(&c) = link_index.get(j.child.link.as_str()) else {
                return Err(self.invalid(el, format!("unknown child link \"{}\"", j.child.link)));
            };
            if let Some(other) = parent_joint[c] {
                return Err(self.invalid(
                    el,
                    format!(
                        "link \"{}\" is already the child of joint \"{}\" (a link has one parent; closed loops are constraints)",
                        j.child.link, robot.joints[other].name
                    ),
                ));
            }
            parent_joint[c] = Some(k);
            children[p].push(k);
            if let urdf_rs::JointType::Spherical = j.joint_type {
                return Err(self.invalid(
                    el,
                    "joint type `spherical` is not part of the URDF specification (supported: revolute, continuous, prismatic, fixed, floating, planar); load the joint as revolute and call Model::set_spherical".into(),
                ));
            }
            if !finite(&j.origin.xyz.0) || !finite(&j.origin.rpy.0) {
                return Err(self.invalid(el, "<origin> has a non-finite entry".into()));
            }
        }
        Ok(LinkGraph {
            link_index,
            parent_joint,
            children,
        })
    }

    /// The root: the one link without a parent joint.
    fn root(&self, graph: &LinkGraph<'_>) -> Result<usize, ModelError> {
        let robot = self.robot;
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&k| graph.parent_joint[k].is_none())
            .collect();
        match roots.as_slice() {
            [r] => Ok(*r),
            [] if robot.links.is_empty() => {
                Err(self.invalid("robot".into(), "has no links".into()))
            }
            [] => Err(self.invalid(
                "robot".into(),
                "has no root link: the joints form a cycle".into(),
            )),
            many => {
                let names: Vec<String> = many
                    .iter()
                    .map(|&k| format!("\"{}\"", robot.links[k].name))
                    .collect();
                Err(self.invalid(
                    "robot".into(),
                    format!(
                        "has {} root links ({}); the links must form one tree",
                        many.len(),
                        names.join(", ")
                    ),
                ))
            }
        }
    }

    /// Depth-first from the root, children in document order: fixed joints merge their
    /// child link into the parent body as a frame, movable joints start a body.
    fn flatten(
        &mut self,
        graph: &LinkGraph<'_>,
        link_inertia: &[Inertia<f64>],
        root: usize,
        root_kind: Root,
    ) -> Result<Flattened<'a>, ModelError> {
        let robot = self.robot;
        let mut tree = Flattened {
            bodies: vec![Body {
                name: robot.links[root].name.clone(),
                inertia: Inertia::zero(),
            }],
            joints: Vec::new(),
            frames: Vec::new(),
            pending_mimic: Vec::new(),
        };
        let mut root_body = 0;
        if root_kind == Root::FreeFlyer {
            if robot.joints.iter().any(|j| j.name == ROOT_JOINT_NAME) {
                return Err(self.invalid(
                    format!("joint \"{ROOT_JOINT_NAME}\""),
                    "the free-flyer root would take this joint's name; rename it".into(),
                ));
            }
            tree.bodies[0].name = UNIVERSE_NAME.into();
            tree.joints.push(free_flyer(
                ROOT_JOINT_NAME,
                0,
                Transform::identity(),
                &robot.links[root].name,
            ));
            tree.bodies.push(Body {
                name: robot.links[root].name.clone(),
                inertia: Inertia::zero(),
            });
            root_body = 1;
        }
        let mut visited = vec![false; robot.links.len()];
        // (link, body, placement): the link's frame sits at `placement` in `body` — or, with
        // `Some(joint)`, the link is reached through that movable joint from `body`, whose
        // frame sits at `placement`; the joint is numbered when its link is visited, so
        // joints are in depth-first order.
        let mut stack: Vec<(usize, usize, Transform<f64>, Option<usize>)> =
            vec![(root, root_body, Transform::identity(), None)];
        while let Some((link, mut body, mut placement, via)) = stack.pop() {
            visited[link] = true;
            if let Some(jk) = via {
                let j = &robot.joints[jk];
                let kind = match j.joint_type {
                    urdf_rs::JointType::Revolute => JointKind::Revolute,
                    urdf_rs::JointType::Continuous => JointKind::Continuous,
                    urdf_rs::JointType::Floating => JointKind::FreeFlyer,
                    urdf_rs::JointType::Planar => JointKind::Planar,
                    _ => JointKind::Prismatic,
                };
                let index = tree.joints.len();
                if let Some(m) = &j.mimic {
                    tree.pending_mimic.push((index, m, j.name.as_str()));
                }
                tree.joints
                    .push(self.movable_joint(j, kind, body, placement)?);
                tree.bodies.push(Body {
                    name: j.child.link.clone(),
                    inertia: Inertia::zero(),
                });
                body = index + 1;
                placement = Transform::identity();
            }
            tree.frames.push(Frame {
                name: robot.links[link].name.clone(),
                body,
                placement,
                inertia: link_inertia[link],
            });
            let next = graph.children[link].iter().map(|&jk| {
                let j = &robot.joints[jk];
                let child = graph.link_index[j.child.link.as_str()];
                let origin = placement.compose(&origin_transform(&j.origin));
                let via = (!matches!(j.joint_type, urdf_rs::JointType::Fixed)).then_some(jk);
                (child, body, origin, via)
            });
            // Push in reverse so the first child in document order is visited first.
            let next: Vec<_> = next.collect();
            stack.extend(next.into_iter().rev());
        }
        if let Some(k) = visited.iter().position(|v| !v) {
            return Err(self.invalid(
                format!("link \"{}\"", robot.links[k].name),
                "is not reachable from the root link (the joints form a cycle)".into(),
            ));
        }
        Ok(tree)
    }

    /// One movable joint: the unit axis (entries within rounding of 0, ±1 snapped), limits
    /// (a continuous joint has none), damping and friction.
    fn movable_joint(
        &mut self,
        j: &urdf_rs::Joint,
        kind: JointKind,
        parent: usize,
        placement: Transform<f64>,
    ) -> Result<Joint, ModelError> {
        let el = format!("joint \"{}\"", j.name);
        if kind == JointKind::FreeFlyer {
            if j.mimic.is_some() {
                return Err(self.invalid(el, "a floating joint cannot <mimic>".into()));
            }
            return Ok(free_flyer(&j.name, parent, placement, &j.child.link));
        }
        let a = j.axis.xyz.0;
        if !finite(&a) {
            return Err(self.invalid(el, "<axis> has a non-finite entry".into()));
        }
        // Normalise after scaling by the largest entry: squares of huge entries (1e300)
        // would overflow to a zero axis, of tiny ones underflow.
        let largest = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if largest < 1e-12 {
            return Err(self.invalid(el, "<axis> is the zero vector".into()));
        }
        let [x, y, z] = a.map(|x| x / largest);
        let norm = (x * x + y * y + z * z).sqrt();
        let mut axis = [x, y, z].map(|x| x / norm);
        for x in &mut axis {
            for c in [0.0, 1.0, -1.0] {
                if (*x - c).abs() <= SNAP_TOLERANCE {
                    *x = c;
                }
            }
        }
        if kind == JointKind::Planar {
            if axis != [0.0, 0.0, 1.0] {
                return Err(self.invalid(
                    el,
                    format!(
                        "planar joint with <axis> {axis:?}: gendyn's planar joint moves in the joint frame's x–y plane (normal [0, 0, 1]; Pinocchio reads every planar joint so, ignoring the axis); give <axis xyz=\"0 0 1\"/> and rotate the joint's <origin> to put the plane where it belongs"
                    ),
                ));
            }
            if j.mimic.is_some() {
                return Err(self.invalid(el, "a planar joint cannot <mimic>".into()));
            }
        }
        let l = &j.limit;
        if [l.effort, l.velocity, l.lower, l.upper]
            .iter()
            .any(|x| x.is_nan())
        {
            return Err(self.invalid(el, "<limit> has a NaN entry".into()));
        }
        let (lower, upper) = match kind {
            JointKind::Continuous | JointKind::Planar => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (l.lower, l.upper),
        };
        if lower > upper {
            self.warnings.push(format!(
                "joint \"{}\": lower limit {lower} > upper limit {upper}",
                j.name
            ));
        }
        // The URDF parser gives a joint without `<limit>` all zeros: a revolute or prismatic
        // joint then has no room to move, which real files rarely mean. Accepted (Pinocchio
        // does too), but said.
        if matches!(kind, JointKind::Revolute | JointKind::Prismatic)
            && lower == 0.0
            && upper == 0.0
        {
            self.warnings.push(format!(
                "joint \"{}\": position limits [0, 0] (no <limit> in the file?): the joint has no room to move within them",
                j.name
            ));
        }
        if l.velocity < 0.0 || l.effort < 0.0 {
            self.warnings.push(format!(
                "joint \"{}\": negative velocity or effort limit (velocity {}, effort {}); planners refuse it",
                j.name, l.velocity, l.effort
            ));
        }
        let (damping, friction) = j
            .dynamics
            .as_ref()
            .map_or((0.0, 0.0), |d| (d.damping, d.friction));
        if !finite(&[damping, friction]) {
            return Err(self.invalid(el, "<dynamics> has a non-finite entry".into()));
        }
        if damping < 0.0 || friction < 0.0 {
            self.warnings.push(format!(
                "joint \"{}\": negative damping or friction",
                j.name
            ));
        }
        Ok(Joint {
            name: j.name.clone(),
            kind,
            idx_q: 0,
            idx_v: 0,
            parent,
            placement,
            axis,
            child_link: j.child.link.clone(),
            limits: JointLimits {
                lower,
                upper,
                velocity: l.velocity,
                effort: l.effort,
            },
            damping,
            friction,
        })
    }

    /// `<mimic>` relations between one-coordinate movable joints (one onto an unknown or fixed joint is
    /// dropped with a warning: the joint keeps its own coordinate either way).
    fn mimics(
        &mut self,
        joints: &[Joint],
        pending: &[(usize, &urdf_rs::Mimic, &str)],
    ) -> Result<Vec<Mimic>, ModelError> {
        let mut mimics = Vec::new();
        for &(index, m, name) in pending {
            let el = format!("joint \"{name}\" <mimic>");
            let Some(leader) = joints.iter().position(|j| j.name == m.joint && j.nv() == 1) else {
                self.warnings.push(format!(
                    "{el}: mimics unknown, fixed or multi-coordinate joint \"{}\"; relation ignored",
                    m.joint
                ));
                continue;
            };
            let multiplier = m.multiplier.unwrap_or(1.0);
            let offset = m.offset.unwrap_or(0.0);
            if !finite(&[multiplier, offset]) {
                return Err(self.invalid(el, "non-finite multiplier or offset".into()));
            }
            if leader == index {
                return Err(self.invalid(el, "a joint cannot mimic itself".into()));
            }
            mimics.push(Mimic {
                joint: index,
                leader,
                multiplier,
                offset,
            });
        }
        // A chain of leaders must end at a joint that follows no one: a cycle leaves every
        // joint on it without a free coordinate.
        let leader_of = |j: usize| mimics.iter().find(|m| m.joint == j).map(|m| m.leader);
        for m in &mimics {
            let mut at = m.leader;
            for _ in 0..mimics.len() {
                match leader_of(at) {
                    Some(next) => at = next,
                    None => break,
                }
                if at == m.joint {
                    let name = &joints[m.joint].name;
                    return Err(self.invalid(
                        format!("joint \"{name}\" <mimic>"),
                        "the <mimic> relations form a cycle through this joint; one joint of the cycle must have its own coordinate".into(),
                    ));
                }
            }
        }
        Ok(mimics)
    }
}

/// A free-flyer joint (URDF `floating`, or the root joint a free-flyer root adds): no axis,
/// no limits, no damping or friction.
fn free_flyer(name: &str, parent: usize, placement: Transform<f64>, child_link: &str) -> Joint {
    Joint {
        name: name.into(),
        kind: JointKind::FreeFlyer,
        idx_q: 0,
        idx_v: 0,
        parent,
        placement,
        axis: [0.0; 3],
        child_link: child_link.into(),
        limits: unbounded_limits(),
        damping: 0.0,
        friction: 0.0,
    }
}

/// Limits of a joint with several coordinates whose file gives none: unbounded positions,
/// no velocity or effort limit (0, as for one-coordinate joints without `<limit>`).
fn unbounded_limits() -> JointLimits {
    JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: 0.0,
        effort: 0.0,
    }
}
