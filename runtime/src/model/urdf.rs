//! Reading a serial chain out of a URDF tree (urdf-rs for the XML).
//!
//! The chain is the path from a named base link down to a named tip link. Fixed joints on
//! the path are composed into the joint origins; every link hanging off the path (through
//! fixed joints, or through movable joints that are not on the path, held at `q = 0`) is
//! lumped into the body of the deepest movable path joint above it. Links above the first
//! movable joint belong to the fixed base. This is the mass model of
//! `tests/data/README.md` ("Mass model").

use super::chain::{
    rpy_to_matrix_snapped, BodyInfo, ChainModel, ChainParams, JointInfo, JointKind, JointLimits,
    QUARTER_TURN_SNAP,
};
use super::error::ModelError;
use super::xml_limits::{self, XmlLimits};
use crate::algebra::{RigidInertia, Sym3, Transform, Vec3};
use std::collections::{HashMap, VecDeque};
use std::path::Path;

/// Standard gravity as in the reference data: `(0, 0, -9.81)` m/s^2 in the base frame.
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// How the URDF is read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UrdfOptions {
    /// Bounds on the XML checked before parsing ([`XmlLimits`]; the defaults are far above
    /// any real robot).
    pub xml: XmlLimits,
    /// Take every `<origin rpy>` angle within this distance (rad) of a multiple of pi/2 as
    /// exactly that multiple, so that the rotations between frames have exact zeros for
    /// the code generator to fold (Baxter writes quarter turns as `1.57079632679`, 4.9e-12
    /// short). `None` (the default) snaps only the rounding of the nearest `f64`
    /// ([`QUARTER_TURN_SNAP`]) and otherwise keeps the URDF as written.
    pub snap_angles: Option<f64>,
    /// The gravity acceleration in the base frame, m/s^2 (`None`: [`GRAVITY`], the base's
    /// z axis up). A wall- or ceiling-mounted arm, or one on a tilted base, sets its own;
    /// it must be finite.
    pub gravity: Option<[f64; 3]>,
}

impl UrdfOptions {
    fn snap(&self) -> f64 {
        self.snap_angles.unwrap_or(QUARTER_TURN_SNAP)
    }
}

/// `g` if every component is finite (what [`UrdfOptions::gravity`] and
/// [`ChainModel::with_gravity`] accept).
pub fn check_gravity(g: [f64; 3]) -> Result<[f64; 3], ModelError> {
    if g.iter().all(|v| v.is_finite()) {
        Ok(g)
    } else {
        Err(ModelError::NonFinite {
            what: format!("gravity {g:?}"),
        })
    }
}

/// Reads `path` and builds the chain `base -> tip`.
pub fn chain_from_urdf_file(
    path: impl AsRef<Path>,
    base: &str,
    tip: &str,
) -> Result<ChainModel, ModelError> {
    chain_from_urdf_file_with(path, base, tip, &UrdfOptions::default())
}

/// [`chain_from_urdf_file`] with reading options.
pub fn chain_from_urdf_file_with(
    path: impl AsRef<Path>,
    base: &str,
    tip: &str,
    opts: &UrdfOptions,
) -> Result<ChainModel, ModelError> {
    let path = path.as_ref();
    // refuse an oversized file before reading it
    if let Ok(meta) = std::fs::metadata(path) {
        opts.xml.check_size(meta.len())?;
    }
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    chain_from_urdf_str_with(&text, base, tip, opts)
}

/// Parses URDF text and builds the chain `base -> tip`.
pub fn chain_from_urdf_str(text: &str, base: &str, tip: &str) -> Result<ChainModel, ModelError> {
    chain_from_urdf_str_with(text, base, tip, &UrdfOptions::default())
}

/// [`chain_from_urdf_str`] with reading options.
pub fn chain_from_urdf_str_with(
    text: &str,
    base: &str,
    tip: &str,
    opts: &UrdfOptions,
) -> Result<ChainModel, ModelError> {
    xml_limits::check(text, &opts.xml)?;
    // Defence in depth: the XML library behind urdf-rs has panicked on inputs the
    // pre-scan now refuses; should it panic on another, that is a malformed file, not a
    // crash of the caller (a build script, say). (Under the fuzzer a panic still aborts.)
    let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(text)).map_err(|p| {
        let message = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        ModelError::ParserPanicked { message }
    })?;
    let robot = parsed.map_err(ModelError::Parse)?;
    chain_from_robot_with(&robot, base, tip, opts)
}

fn check_finite(what: impl FnOnce() -> String, values: &[f64]) -> Result<(), ModelError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ModelError::NonFinite { what: what() })
    }
}

fn pose_to_transform(
    pose: &urdf_rs::Pose,
    opts: &UrdfOptions,
    what: impl Fn() -> String,
) -> Result<Transform<f64>, ModelError> {
    check_finite(|| format!("{} <origin xyz>", what()), &pose.xyz.0)?;
    check_finite(|| format!("{} <origin rpy>", what()), &pose.rpy.0)?;
    Ok(Transform {
        rot: rpy_to_matrix_snapped(pose.rpy.0, opts.snap()),
        trans: Vec3::from_f64(pose.xyz.0),
    })
}

/// The inertia of one link, in its own frame, checked.
fn link_inertia(link: &urdf_rs::Link, opts: &UrdfOptions) -> Result<RigidInertia<f64>, ModelError> {
    let inl = &link.inertial;
    let i = &inl.inertia;
    let name = &link.name;
    check_finite(
        || format!("link '{name}' <inertial>"),
        &[inl.mass.value, i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    )?;
    let frame = pose_to_transform(&inl.origin, opts, || format!("link '{name}' <inertial>"))?;
    let m = inl.mass.value;
    if m < 0.0 {
        return Err(ModelError::NegativeMass {
            link: name.clone(),
            mass: m,
        });
    }
    let ic = Sym3 {
        xx: i.ixx,
        yy: i.iyy,
        zz: i.izz,
        xy: i.ixy,
        xz: i.ixz,
        yz: i.iyz,
    };
    let eig = nalgebra::Matrix3::from_fn(|r, c| ic.to_mat3().m[r][c]).symmetric_eigenvalues();
    let min = eig.min();
    let scale = ic.xx.abs() + ic.yy.abs() + ic.zz.abs();
    if min < -1e-12 - 1e-9 * scale {
        return Err(ModelError::InertiaNotPsd {
            link: name.clone(),
            min_eigenvalue: min,
        });
    }
    // Inertia about the centre of mass in the frame rotated by <origin rpy>, turned into
    // link-frame axes: E I E^T.
    let ic_link = ic.congruence(&frame.rot);
    Ok(RigidInertia::from_com(m, frame.trans, ic_link))
}

/// Builds the chain from a parsed URDF.
pub fn chain_from_robot(
    robot: &urdf_rs::Robot,
    base: &str,
    tip: &str,
) -> Result<ChainModel, ModelError> {
    chain_from_robot_with(robot, base, tip, &UrdfOptions::default())
}

/// Names, listed for an error: at most ten, then how many more.
fn listed(names: &[&str]) -> String {
    let mut s = names
        .iter()
        .take(10)
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > 10 {
        s.push_str(&format!(" and {} more", names.len() - 10));
    }
    s
}

/// The link graph of a URDF that [`validate_tree`] has checked: link name -> index into
/// `robot.links`, child link -> index of the joint whose child it is.
pub struct LinkTree<'a> {
    pub links: HashMap<&'a str, usize>,
    pub parent_joint: HashMap<&'a str, usize>,
}

/// Checks the whole link graph, not just the path the chain takes: unique link and
/// joint names, every joint's links defined, one parent per link, no cycle, one root.
/// Linear in the size of the description. Returns the graph's maps for the caller.
pub fn validate_tree(robot: &urdf_rs::Robot) -> Result<LinkTree<'_>, ModelError> {
    let mut links: HashMap<&str, usize> = HashMap::with_capacity(robot.links.len());
    for (i, l) in robot.links.iter().enumerate() {
        if links.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateLink {
                link: l.name.clone(),
            });
        }
    }
    let mut joint_names = std::collections::HashSet::with_capacity(robot.joints.len());
    for j in &robot.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(ModelError::DuplicateJoint {
                joint: j.name.clone(),
            });
        }
    }
    let mut parent_of: HashMap<&str, usize> = HashMap::with_capacity(robot.joints.len());
    for (ji, j) in robot.joints.iter().enumerate() {
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains_key(l.as_str()) {
                return Err(ModelError::DanglingJoint {
                    joint: j.name.clone(),
                    role,
                    link: l.clone(),
                });
            }
        }
        if let Some(&prev) = parent_of.get(j.child.link.as_str()) {
            return Err(ModelError::NotATree {
                link: j.child.link.clone(),
                first: robot.joints[prev].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_of.insert(j.child.link.as_str(), ji);
    }
    // cycles: walk up from every link; 1 = on the current walk, 2 = known to reach a root
    let mut state: HashMap<&str, u8> = HashMap::with_capacity(robot.links.len());
    for l in &robot.links {
        let mut walk: Vec<&str> = Vec::new();
        let mut cur = l.name.as_str();
        loop {
            match state.get(cur) {
                Some(2) => break,
                Some(_) => {
                    // `cur` is on this walk: the links from it on form a cycle
                    let start = walk.iter().position(|&x| x == cur).unwrap_or(0);
                    let cycle: Vec<&str> = walk[start..].to_vec();
                    let joints: Vec<&str> = cycle
                        .iter()
                        .filter_map(|c| parent_of.get(c).map(|&ji| robot.joints[ji].name.as_str()))
                        .collect();
                    return Err(ModelError::Cycle {
                        links: listed(&cycle),
                        joints: listed(&joints),
                    });
                }
                None => {}
            }
            state.insert(cur, 1);
            walk.push(cur);
            match parent_of.get(cur) {
                Some(&ji) => cur = robot.joints[ji].parent.link.as_str(),
                None => break,
            }
        }
        for w in walk {
            state.insert(w, 2);
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_of.contains_key(l))
        .collect();
    if roots.len() > 1 {
        return Err(ModelError::MultipleRoots {
            count: roots.len(),
            roots: listed(&roots),
        });
    }
    Ok(LinkTree {
        links,
        parent_joint: parent_of,
    })
}

/// [`chain_from_robot`] with reading options.
pub fn chain_from_robot_with(
    robot: &urdf_rs::Robot,
    base: &str,
    tip: &str,
    opts: &UrdfOptions,
) -> Result<ChainModel, ModelError> {
    let LinkTree {
        links,
        parent_joint,
    } = validate_tree(robot)?;
    for (role, name) in [("base", base), ("tip", tip)] {
        if !links.contains_key(name) {
            let mut known: Vec<String> = links.keys().map(|l| l.to_string()).collect();
            known.sort();
            return Err(ModelError::UnknownLink {
                role,
                link: name.to_string(),
                links: known,
            });
        }
    }
    // parent link -> its child joints
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        children.entry(j.parent.link.as_str()).or_default().push(ji);
    }

    // Walk up from the tip to the base (it ends: the tree has no cycle).
    let mut path = Vec::new();
    let mut link = tip;
    while link != base {
        let Some(&ji) = parent_joint.get(link) else {
            return Err(ModelError::TipNotBelowBase {
                base: base.to_string(),
                tip: tip.to_string(),
            });
        };
        path.push(ji);
        link = robot.joints[ji].parent.link.as_str();
    }
    path.reverse();

    // Path joints: merge fixed joints, collect movable ones.
    let mut movable_index: HashMap<usize, usize> = HashMap::new();
    let mut joints_info = Vec::new();
    let mut origins = Vec::new();
    let mut urdf_path = Vec::new();
    let mut pending = Transform::identity();
    for &ji in &path {
        let j = &robot.joints[ji];
        let jname = || format!("joint '{}'", j.name);
        let origin = pose_to_transform(&j.origin, opts, jname)?;
        use urdf_rs::JointType as T;
        let kind = match j.joint_type {
            T::Fixed => None,
            T::Revolute => Some(JointKind::Revolute),
            T::Continuous => Some(JointKind::Continuous),
            T::Prismatic => Some(JointKind::Prismatic),
            T::Floating | T::Planar | T::Spherical => {
                return Err(ModelError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{:?}", j.joint_type).to_lowercase(),
                })
            }
        };
        urdf_path.push((j.name.clone(), format!("{:?}", j.joint_type).to_lowercase()));
        let Some(kind) = kind else {
            pending = pending.compose(&origin);
            continue;
        };
        if let Some(m) = &j.mimic {
            return Err(ModelError::MimicOnPath {
                joint: j.name.clone(),
                leader: m.joint.clone(),
            });
        }
        check_finite(|| format!("joint '{}' <axis>", j.name), &j.axis.xyz.0)?;
        let axis = Vec3::from_f64(j.axis.xyz.0);
        let norm = axis.norm();
        if norm < 1e-12 {
            return Err(ModelError::ZeroAxis {
                joint: j.name.clone(),
            });
        }
        let lim = &j.limit;
        check_finite(
            || format!("joint '{}' <limit>", j.name),
            &[lim.lower, lim.upper, lim.velocity, lim.effort],
        )?;
        let positive_or_inf = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
        let limits = if kind == JointKind::Continuous {
            JointLimits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                velocity: positive_or_inf(lim.velocity),
                effort: positive_or_inf(lim.effort),
            }
        } else {
            if lim.lower > lim.upper {
                return Err(ModelError::InvalidLimits {
                    joint: j.name.clone(),
                    lower: lim.lower,
                    upper: lim.upper,
                });
            }
            JointLimits {
                lower: lim.lower,
                upper: lim.upper,
                velocity: positive_or_inf(lim.velocity),
                effort: positive_or_inf(lim.effort),
            }
        };
        movable_index.insert(ji, joints_info.len());
        joints_info.push(JointInfo {
            name: j.name.clone(),
            kind,
            limits,
        });
        origins.push((kind, pending.compose(&origin), axis.scale(1.0 / norm)));
        pending = Transform::identity();
    }
    if joints_info.is_empty() {
        return Err(ModelError::NoMovableJoint {
            base: base.to_string(),
            tip: tip.to_string(),
        });
    }
    let tip_transform = pending;

    // Lump every link below the base into the body of the deepest movable path joint
    // above it (breadth first; every link is reached once since each has one parent).
    let n = joints_info.len();
    let mut inertias = vec![RigidInertia::<f64>::zero(); n];
    let mut body_links: Vec<Vec<String>> = vec![Vec::new(); n];
    let mut fixed_to_base = Vec::new();
    let mut queue: VecDeque<(&str, Option<usize>, Transform<f64>)> = VecDeque::new();
    queue.push_back((base, None, Transform::identity()));
    let mut visited = 0usize;
    while let Some((lname, body, frame)) = queue.pop_front() {
        visited += 1;
        if visited > robot.links.len() {
            break; // unreachable with unique parents; guards against a malformed graph
        }
        let link = &robot.links[links[lname]];
        match body {
            None => fixed_to_base.push(lname.to_string()),
            Some(b) => {
                let li = link_inertia(link, opts)?;
                if li.mass != 0.0 || li.i_o != Sym3::zeros() {
                    inertias[b] = inertias[b].add(&li.to_parent(&frame));
                }
                body_links[b].push(lname.to_string());
            }
        }
        if let Some(cj) = children.get(lname) {
            for &ji in cj {
                let j = &robot.joints[ji];
                let child = j.child.link.as_str();
                if let Some(&mi) = movable_index.get(&ji) {
                    queue.push_back((child, Some(mi), Transform::identity()));
                } else {
                    let origin =
                        pose_to_transform(&j.origin, opts, || format!("joint '{}'", j.name))?;
                    queue.push_back((child, body, frame.compose(&origin)));
                }
            }
        }
    }

    let bodies = (0..n)
        .map(|b| {
            let i = &inertias[b];
            let com = if i.mass > 0.0 {
                i.h.scale(1.0 / i.mass)
            } else {
                Vec3::zeros()
            };
            // I_c = I_o + m [c]x^2 = I_o - m (|c|^2 1 - c c^T)
            let mc = com.scale(i.mass);
            let shift = Sym3::neg_skew_sym_product(com, mc).scale_half();
            let ic = i.i_o.sub(&shift).to_mat3();
            BodyInfo {
                joint: joints_info[b].name.clone(),
                links: body_links[b].clone(),
                mass: i.mass,
                com: com.to_array(),
                inertia_about_com: ic.m,
            }
        })
        .collect();

    let params = ChainParams::new(
        origins
            .into_iter()
            .zip(inertias)
            .map(|((k, o, a), i)| (k, o, a, i))
            .collect(),
        tip_transform,
        Vec3::from_f64(check_gravity(opts.gravity.unwrap_or(GRAVITY))?),
    );
    Ok(ChainModel {
        base: base.to_string(),
        tip: tip.to_string(),
        joints: joints_info,
        urdf_path,
        bodies,
        links_fixed_to_base: fixed_to_base,
        params,
    })
}
