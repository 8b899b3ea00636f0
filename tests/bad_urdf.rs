//! A clear typed error, naming the culprit, for every kind of broken robot description;
//! and the URDF defaults honoured on good ones.

use udq::runtime::model::{chain_from_urdf_file, chain_from_urdf_str};
use udq::runtime::{GenericChain, JointKind, Kinodynamics, ModelError};

const INERTIAL: &str = r#"<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.0"/>
  <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

/// A two-joint arm base -> l1 -> l2 -> tool with pieces that a test can replace.
fn arm(j2_type: &str, j2_extra: &str, l2_inertial: &str, extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="t">
  <link name="base"/>
  <link name="l1">{INERTIAL}</link>
  <link name="l2">{l2_inertial}</link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="j2" type="{j2_type}">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    {j2_extra}
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l2"/><child link="tool"/><origin xyz="0 0 0.2"/>
  </joint>
  {extra}
</robot>"#
    )
}

const LIMIT: &str = r#"<axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="5" velocity="1"/>"#;

fn good() -> String {
    arm("revolute", LIMIT, INERTIAL, "")
}

fn err(text: &str, base: &str, tip: &str) -> ModelError {
    match chain_from_urdf_str(text, base, tip) {
        Ok(m) => panic!("expected an error, got a model with {} joints", m.dof()),
        Err(e) => e,
    }
}

#[test]
fn the_template_itself_is_good() {
    let m = chain_from_urdf_str(&good(), "base", "tool").unwrap();
    assert_eq!(m.joint_names(), ["j1", "j2"]);
    assert_eq!(m.bodies[1].links, ["l2", "tool"]);
}

#[test]
fn unreadable_file() {
    let e = chain_from_urdf_file("/nonexistent/robot.urdf", "base", "tool").unwrap_err();
    assert!(matches!(e, ModelError::Io { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/robot.urdf"));
}

#[test]
fn malformed_xml() {
    let text = good().replace("</robot>", "");
    assert!(matches!(err(&text, "base", "tool"), ModelError::Parse(_)));
    let text = good().replace(r#"<mass value="1.0"/>"#, r#"<mass value="heavy"/>"#);
    assert!(matches!(err(&text, "base", "tool"), ModelError::Parse(_)));
}

#[test]
fn unknown_base_or_tip() {
    match err(&good(), "nope", "tool") {
        ModelError::UnknownLink { role, link, .. } => {
            assert_eq!((role, link.as_str()), ("base", "nope"))
        }
        e => panic!("{e}"),
    }
    match err(&good(), "base", "hand") {
        ModelError::UnknownLink { role, link, .. } => {
            assert_eq!((role, link.as_str()), ("tip", "hand"))
        }
        e => panic!("{e}"),
    }
    // a near miss: "did you mean", and the list of links
    let e = err(&good(), "base", "tol");
    let message = e.to_string();
    assert!(
        message.starts_with(
            "the tip link 'tol' is not defined in the URDF (did you mean 'tool'? its "
        ),
        "{message}"
    );
    if let ModelError::UnknownLink { links, .. } = &e {
        assert!(links.iter().any(|l| l == "tool") && links.windows(2).all(|w| w[0] <= w[1]));
        for l in links {
            assert!(message.contains(l.as_str()), "{message}");
        }
    }
    // far from every link: the list alone
    let message = err(&good(), "base", "gripper_camera_optical_frame").to_string();
    assert!(
        !message.contains("did you mean") && message.contains("links: "),
        "{message}"
    );
}

#[test]
fn tip_not_below_base() {
    assert!(matches!(
        err(&good(), "l2", "l1"),
        ModelError::TipNotBelowBase { .. }
    ));
    let text = arm(
        "revolute",
        LIMIT,
        INERTIAL,
        r#"<link name="side"/>
      <joint name="js" type="fixed"><parent link="base"/><child link="side"/></joint>"#,
    );
    let e = err(&text, "side", "tool");
    assert!(matches!(e, ModelError::TipNotBelowBase { .. }), "{e}");
    assert!(e.to_string().contains("'tool'") && e.to_string().contains("'side'"));
}

#[test]
fn floating_and_planar_joints_on_the_path() {
    for kind in ["floating", "planar"] {
        match err(&arm(kind, "", INERTIAL, ""), "base", "tool") {
            ModelError::UnsupportedJoint { joint, kind: k } => {
                assert_eq!(joint, "j2");
                assert_eq!(k, kind);
            }
            e => panic!("{e}"),
        }
    }
}

#[test]
fn mimic_joint_on_the_path() {
    let extra = format!(r#"{LIMIT}<mimic joint="j1" multiplier="2"/>"#);
    match err(&arm("revolute", &extra, INERTIAL, ""), "base", "tool") {
        ModelError::MimicOnPath { joint, leader } => {
            assert_eq!((joint.as_str(), leader.as_str()), ("j2", "j1"))
        }
        e => panic!("{e}"),
    }
}

#[test]
fn zero_axis_on_a_movable_joint() {
    let extra = r#"<axis xyz="0 0 0"/><limit lower="-2" upper="2" effort="5" velocity="1"/>"#;
    match err(&arm("revolute", extra, INERTIAL, ""), "base", "tool") {
        ModelError::ZeroAxis { joint } => assert_eq!(joint, "j2"),
        e => panic!("{e}"),
    }
}

#[test]
fn axis_on_a_fixed_joint_is_ignored_even_zero() {
    let text = good().replace(
        r#"<origin xyz="0 0 0.2"/>"#,
        r#"<origin xyz="0 0 0.2"/><axis xyz="0 0 0"/>"#,
    );
    let m = chain_from_urdf_str(&text, "base", "tool").unwrap();
    assert_eq!(m.dof(), 2);
}

#[test]
fn non_finite_numbers() {
    let text = good().replace(
        r#"<origin xyz="0 0 0.3" rpy="0 0 0"/>"#,
        r#"<origin xyz="0 NaN 0.3" rpy="0 0 0"/>"#,
    );
    match err(&text, "base", "tool") {
        ModelError::NonFinite { what } => assert!(
            what.contains("joint 'j2'") && what.contains("xyz"),
            "{what}"
        ),
        e => panic!("{e}"),
    }
    let text = arm(
        "revolute",
        LIMIT,
        &INERTIAL.replace(r#"izz="0.01""#, r#"izz="inf""#),
        "",
    );
    match err(&text, "base", "tool") {
        ModelError::NonFinite { what } => assert!(what.contains("link 'l2'"), "{what}"),
        e => panic!("{e}"),
    }
    let text = arm(
        "revolute",
        &LIMIT.replace("0 1 0", "0 1 -inf"),
        INERTIAL,
        "",
    );
    match err(&text, "base", "tool") {
        ModelError::NonFinite { what } => assert!(what.contains("joint 'j2' <axis>"), "{what}"),
        e => panic!("{e}"),
    }
}

#[test]
fn negative_mass() {
    let text = arm("revolute", LIMIT, &INERTIAL.replace("1.0", "-2.5"), "");
    match err(&text, "base", "tool") {
        ModelError::NegativeMass { link, mass } => {
            assert_eq!(link, "l2");
            assert_eq!(mass, -2.5);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn inertia_not_positive_semidefinite() {
    let bad = INERTIAL.replace(r#"ixy="0""#, r#"ixy="0.05""#);
    match err(&arm("revolute", LIMIT, &bad, ""), "base", "tool") {
        ModelError::InertiaNotPsd {
            link,
            min_eigenvalue,
        } => {
            assert_eq!(link, "l2");
            assert!((min_eigenvalue + 0.04).abs() < 1e-12, "{min_eigenvalue}");
        }
        e => panic!("{e}"),
    }
}

#[test]
fn a_link_with_two_parents() {
    let extra =
        r#"<joint name="again" type="fixed"><parent link="base"/><child link="l2"/></joint>"#;
    match err(&arm("revolute", LIMIT, INERTIAL, extra), "base", "tool") {
        ModelError::NotATree {
            link,
            first,
            second,
        } => {
            assert_eq!(
                (link.as_str(), first.as_str(), second.as_str()),
                ("l2", "j2", "again")
            )
        }
        e => panic!("{e}"),
    }
}

#[test]
fn a_joint_to_a_missing_link() {
    let extra = r#"<joint name="ghost_joint" type="fixed"><parent link="l2"/><child link="ghost"/></joint>"#;
    match err(&arm("revolute", LIMIT, INERTIAL, extra), "base", "tool") {
        ModelError::DanglingJoint { joint, role, link } => {
            assert_eq!(
                (joint.as_str(), role, link.as_str()),
                ("ghost_joint", "child", "ghost")
            )
        }
        e => panic!("{e}"),
    }
}

#[test]
fn limits_upside_down() {
    let extra = r#"<axis xyz="0 1 0"/><limit lower="2" upper="-2" effort="5" velocity="1"/>"#;
    assert!(matches!(
        err(&arm("revolute", extra, INERTIAL, ""), "base", "tool"),
        ModelError::InvalidLimits { .. }
    ));
}

#[test]
fn only_fixed_joints() {
    assert!(matches!(
        err(&good(), "l2", "tool"),
        ModelError::NoMovableJoint { .. }
    ));
}

#[test]
fn urdf_defaults() {
    // No <origin>, no <axis>, no <inertial>; a joint named like a link.
    let text = r#"<robot name="d">
      <link name="base"/><link name="a"><inertial><mass value="2"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="b"/>
      <joint name="a" type="continuous"><parent link="base"/><child link="a"/></joint>
      <joint name="jb" type="prismatic"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 1"/><axis xyz="0 0 2"/><limit lower="0" upper="1" effort="3" velocity="1"/></joint>
    </robot>"#;
    let m = chain_from_urdf_str(text, "base", "b").unwrap();
    assert_eq!(m.joints[0].kind, JointKind::Continuous);
    assert_eq!(m.joints[0].name, "a");
    assert_eq!(m.joints[0].limits.lower, f64::NEG_INFINITY);
    assert_eq!(m.joints[1].kind, JointKind::Prismatic);
    assert_eq!(m.joints[1].limits.effort, 3.0);
    // axis (1, 0, 0) by default; the prismatic axis normalised to (0, 0, 1).
    assert_eq!(m.params.joints[0].axis.to_array(), [1.0, 0.0, 0.0]);
    assert_eq!(m.params.joints[1].axis.to_array(), [0.0, 0.0, 1.0]);
    assert_eq!(m.bodies[1].mass, 0.0);
    // Rotating 90 deg about x, then sliding 0.5: the tip moves to (0, -1.5, 0).
    let mut c = GenericChain::new(m);
    let x = c.fk(&[std::f64::consts::FRAC_PI_2, 0.5]).unwrap();
    let t = x.translation().to_array();
    assert!(
        (t[0]).abs() < 1e-15 && (t[1] + 1.5).abs() < 1e-15 && t[2].abs() < 1e-15,
        "{t:?}"
    );
    // gravity torque: only body a (2 kg at the joint axis) -> zero torque about x at q
    let mut g = [0.0; 2];
    c.gravity(&[0.3, 0.2], &mut g).unwrap();
    assert!(g[0].abs() < 1e-14 && g[1].abs() < 1e-14, "{g:?}");
}

#[test]
fn error_messages_name_the_problem() {
    let e = err(&good(), "base", "hand");
    assert_eq!(
        e.to_string(),
        "the tip link 'hand' is not defined in the URDF (its 4 links: base, l1, l2, tool)"
    );
}

// ---- the whole link graph (not just the chain's path) ----

#[test]
fn a_closed_loop_is_not_a_tree() {
    // base -> l1 -> l2 -> l3 -> base, and a branch from l1 to the tool: walking up from the
    // tool reaches the base, but the loop makes the description no tree
    let text = r#"<robot name="loop">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="c" type="revolute"><parent link="l2"/><child link="l3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="d" type="fixed"><parent link="l3"/><child link="base"/></joint>
  <joint name="t" type="revolute"><parent link="l1"/><child link="tool"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;
    let e = err(text, "base", "tool");
    match &e {
        ModelError::Cycle { links, joints } => {
            for l in ["'base'", "'l1'", "'l2'", "'l3'"] {
                assert!(links.contains(l), "{e}");
            }
            for j in ["'a'", "'b'", "'c'", "'d'"] {
                assert!(joints.contains(j), "{e}");
            }
            assert!(!links.contains("tool"), "{e}");
        }
        _ => panic!("{e}"),
    }
    // a joint from a link to itself is a cycle of one
    let e = err(
        &arm(
            "revolute",
            LIMIT,
            INERTIAL,
            r#"<link name="x"/><joint name="self" type="fixed"><parent link="x"/><child link="x"/></joint>"#,
        ),
        "base",
        "tool",
    );
    assert!(
        matches!(&e, ModelError::Cycle { links, .. } if links == "'x'"),
        "{e}"
    );
}

#[test]
fn duplicate_links_and_joints() {
    let e = err(
        &arm("revolute", LIMIT, INERTIAL, r#"<link name="l1"/>"#),
        "base",
        "tool",
    );
    assert!(
        matches!(&e, ModelError::DuplicateLink { link } if link == "l1"),
        "{e}"
    );
    let extra = r#"<link name="x"/><joint name="j1" type="fixed"><parent link="tool"/><child link="x"/></joint>"#;
    let e = err(&arm("revolute", LIMIT, INERTIAL, extra), "base", "tool");
    assert!(
        matches!(&e, ModelError::DuplicateJoint { joint } if joint == "j1"),
        "{e}"
    );
    assert_eq!(e.to_string(), "joint 'j1' is defined more than once");
}

#[test]
fn more_than_one_root() {
    let extra = r#"<link name="floating_a"/><link name="floating_b"/><link name="c"/>
      <joint name="bc" type="fixed"><parent link="floating_b"/><child link="c"/></joint>"#;
    let e = err(&arm("revolute", LIMIT, INERTIAL, extra), "base", "tool");
    match &e {
        ModelError::MultipleRoots { count, roots } => {
            assert_eq!(*count, 3);
            assert_eq!(roots, "'base', 'floating_a', 'floating_b'");
        }
        _ => panic!("{e}"),
    }
}

#[test]
fn a_joint_off_the_path_naming_a_missing_link() {
    let extra = r#"<joint name="camera" type="fixed"><parent link="l1"/><child link="camera_link"/></joint>"#;
    let e = err(&arm("revolute", LIMIT, INERTIAL, extra), "base", "tool");
    assert!(
        matches!(&e, ModelError::DanglingJoint { joint, role: "child", link } if joint == "camera" && link == "camera_link"),
        "{e}"
    );
}

// ---- bounded parsing ----

use udq::runtime::model::{chain_from_urdf_file_with, chain_from_urdf_str_with};
use udq::runtime::model::{UrdfOptions, XmlLimits};

fn limited(text: &str, xml: XmlLimits) -> ModelError {
    let opts = UrdfOptions {
        xml,
        ..UrdfOptions::default()
    };
    match chain_from_urdf_str_with(text, "base", "tool", &opts) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

#[test]
fn deep_nesting_is_refused_before_the_parser_sees_it() {
    // 50,000 levels used to overflow the parser's stack and abort the process
    let depth = 50_000;
    let mut text = String::from("<robot name=\"deep\">\n<link name=\"base\"/>\n");
    text.push_str(&"<a>".repeat(depth));
    text.push_str(&"</a>".repeat(depth));
    text.push_str("\n</robot>");
    let e = err(&text, "base", "tool");
    match &e {
        ModelError::XmlLimit { what, limit, line } => {
            assert_eq!(
                (*what, *limit, *line),
                ("levels of element nesting", 256, 3)
            );
        }
        _ => panic!("{e}"),
    }
    assert!(
        e.to_string().contains("256 levels of element nesting"),
        "{e}"
    );
    // nesting at the limit is the parser's to judge (here: valid XML, not a valid chain)
    let mut ok = String::from("<robot name=\"d\"><link name=\"base\"/><link name=\"tool\"/>");
    ok.push_str(&"<a>".repeat(200));
    ok.push_str(&"</a>".repeat(200));
    ok.push_str("</robot>");
    assert!(!matches!(
        err(&ok, "base", "tool"),
        ModelError::XmlLimit { .. }
    ));
}

#[test]
fn every_xml_limit_names_itself_and_its_line() {
    let good = good();
    let tight = |f: fn(&mut XmlLimits)| {
        let mut l = XmlLimits::default();
        f(&mut l);
        l
    };
    let cases: [(XmlLimits, &str); 6] = [
        (tight(|l| l.max_bytes = 100), "bytes of text"),
        (tight(|l| l.max_depth = 2), "levels of element nesting"),
        (tight(|l| l.max_elements = 10), "elements"),
        (tight(|l| l.max_attributes = 3), "attributes on one element"),
        (tight(|l| l.max_name_len = 4), "bytes in an element name"),
        (
            tight(|l| l.max_value_len = 3),
            "bytes in an attribute value",
        ),
    ];
    for (lim, what) in cases {
        let e = limited(&good, lim);
        assert!(
            matches!(&e, ModelError::XmlLimit { what: w, .. } if *w == what),
            "{what}: {e}"
        );
    }
    // the default limits pass every bundled robot (and this one)
    assert!(chain_from_urdf_str_with(&good, "base", "tool", &UrdfOptions::default()).is_ok());
    // the line of the offending element: the 4th element (link l1) with at most 3 elements
    let e = limited(&good, tight(|l| l.max_elements = 3));
    assert!(matches!(e, ModelError::XmlLimit { line: 4, .. }), "{e}");
    // comments, CDATA and declarations are not elements and may hold '<' and '>'
    let commented = good.replace(
        "<robot name=\"t\">",
        "<robot name=\"t\"><!-- <a><b><c> --><![CDATA[<x><y>]]><?pi <z>?>",
    );
    assert!(chain_from_urdf_str_with(
        &commented,
        "base",
        "tool",
        &UrdfOptions {
            xml: tight(|l| l.max_depth = 4),
            ..UrdfOptions::default()
        }
    )
    .is_ok());
    // a quoted '>' does not end a tag
    let quoted = good.replace("<robot name=\"t\">", "<robot name=\"a>b\">");
    assert!(chain_from_urdf_str(&quoted, "base", "tool").is_ok());
}

#[test]
fn an_oversized_file_is_refused_unread() {
    let dir = std::env::temp_dir().join(format!("udq-bad-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("big.urdf");
    std::fs::write(&p, good()).unwrap();
    let opts = UrdfOptions {
        xml: XmlLimits {
            max_bytes: 200,
            ..XmlLimits::default()
        },
        ..UrdfOptions::default()
    };
    let e = chain_from_urdf_file_with(&p, "base", "tool", &opts).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::XmlLimit {
                what: "bytes of text",
                limit: 200,
                ..
            }
        ),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Found by fuzzing (`fuzz/`, target urdf_raw): the XML library behind urdf-rs panicked
/// ("No namespace prefix bound") on a declaration of the reserved prefix `xmlns`. Now a
/// typed error; and namespace variants around it are errors or models, never panics.
#[test]
fn fuzz_regression_reserved_namespace_prefix() {
    let e = err(r#"<r xmlns:xmlns="t"/>"#, "base", "tool");
    assert!(
        matches!(&e, ModelError::ReservedNamespace { name, .. } if name == "xmlns:xmlns")
            && e.to_string().contains("reserved namespace prefix 'xmlns'"),
        "{e}"
    );
    for text in [
        r#"<robot xmlns:xmlns = "t" name="x"/>"#,
        r#"<robot name="x" xmlns:a="u"><link a:b="c" name="base"/><link name="tool"/></robot>"#,
        r#"<robot name="x"><link q:b="c" name="base"/></robot>"#,
        r#"<robot name="x" xmlns="u" xmlns:xml="v"><link name="base"/></robot>"#,
        r#"<a:robot xmlns:a="u" name="x"/>"#,
    ] {
        let r = std::panic::catch_unwind(|| chain_from_urdf_str(text, "base", "tool"));
        assert!(matches!(r, Ok(Err(_))), "{text}: {r:?}");
    }
}
