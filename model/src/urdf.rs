//! The URDF subset a UR arm and its tool need, read with `roxmltree`.
//!
//! Read: `<robot name>`; every `<link name>` with its `<collision>` elements
//! (`<origin xyz rpy>`, `<geometry>` holding one `<mesh filename [scale]>`,
//! `<box size>`, `<cylinder radius length>` or `<sphere radius>`); every
//! `<joint name type>` with `<parent link>`, `<child link>`, `<origin>`,
//! `<axis xyz>` and `<limit lower upper velocity>`. Visual and inertial
//! elements, materials, transmissions and anything else are skipped: only
//! collision geometry is fitted.
//!
//! Every number must be finite; every error names the element (link or
//! joint name), the attribute and the byte offset and line in the file.

use std::fmt;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The largest URDF read, bytes (4 MiB). UR's expanded URDFs are about
/// 12 KB, MotionBenchMaker's UR5 with its gripper 17 KB.
pub const MAX_URDF_BYTES: usize = 4 << 20;

/// The most XML nodes parsed: a cap on memory for hostile input.
const MAX_NODES: u32 = 200_000;

/// Where an element starts in the URDF text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Pos {
    /// Byte offset from the start of the file.
    pub byte: usize,
    /// 1-based line.
    pub line: u32,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "byte {}, line {}", self.byte, self.line)
    }
}

/// A URDF that could not be read: where, which element, what.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum UrdfError {
    /// More than [`MAX_URDF_BYTES`].
    TooLarge {
        /// The file's size, bytes.
        bytes: usize,
    },
    /// Not well-formed XML (roxmltree's message carries the line and column).
    Xml {
        /// roxmltree's description.
        message: String,
    },
    /// An element is missing, malformed or out of range.
    Element {
        /// Where the element starts.
        at: Pos,
        /// The element: `joint 'elbow_joint' <origin> xyz`.
        element: String,
        /// What is wrong.
        message: String,
    },
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UrdfError::TooLarge { bytes } => write!(
                f,
                "URDF of {bytes} bytes is larger than the {} MiB read",
                MAX_URDF_BYTES >> 20
            ),
            UrdfError::Xml { message } => write!(f, "URDF is not well-formed XML: {message}"),
            UrdfError::Element {
                at,
                element,
                message,
            } => write!(f, "URDF {at}: {element}: {message}"),
        }
    }
}

impl std::error::Error for UrdfError {}

/// Collision geometry, in the collision element's own frame, metres.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A mesh file, as the URDF names it, with its per-axis scale.
    Mesh {
        /// `filename` as written (`package://…`, `file://…` or a relative path).
        filename: String,
        /// `scale`, default `1 1 1`.
        scale: [f64; 3],
    },
    /// A box centred on the origin, full edge lengths.
    Box {
        /// Edge lengths along x, y, z.
        size: [f64; 3],
    },
    /// A cylinder along z, centred on the origin.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Length along z.
        length: f64,
    },
    /// A sphere centred on the origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

/// One `<collision>` element.
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    /// `<origin>`: the geometry's frame in the link frame.
    pub origin: Isometry3<f64>,
    /// The geometry.
    pub geometry: Geometry,
    /// Where the element starts.
    pub at: Pos,
}

/// One `<link>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// `name`.
    pub name: String,
    /// Its collision elements, in file order.
    pub collisions: Vec<Collision>,
    /// Where the element starts.
    pub at: Pos,
}

/// A joint's `type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// `fixed`.
    Fixed,
    /// `revolute` (with position limits).
    Revolute,
    /// `continuous` (a revolute joint without position limits).
    Continuous,
    /// `prismatic`.
    Prismatic,
    /// `floating`.
    Floating,
    /// `planar`.
    Planar,
}

impl JointKind {
    /// The URDF spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
        }
    }
}

/// `<limit>` of a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    /// `lower`, radians (metres for prismatic); default 0 as URDF says.
    pub lower: f64,
    /// `upper`; default 0.
    pub upper: f64,
    /// `velocity`, rad/s; `None` when absent.
    pub velocity: Option<f64>,
}

/// One `<joint>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// `name`.
    pub name: String,
    /// `type`.
    pub kind: JointKind,
    /// `<parent link>`.
    pub parent: String,
    /// `<child link>`.
    pub child: String,
    /// `<origin>`: the child frame at zero joint angle in the parent frame.
    pub origin: Isometry3<f64>,
    /// `<axis xyz>`, unit length (default x, as URDF says).
    pub axis: Vector3<f64>,
    /// `<limit>`, if given.
    pub limit: Option<Limit>,
    /// Where the element starts.
    pub at: Pos,
}

/// A parsed URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct Urdf {
    /// `<robot name>`.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<Link>,
    /// Joints, in file order.
    pub joints: Vec<Joint>,
}

struct Ctx<'a, 'i> {
    doc: &'a roxmltree::Document<'i>,
}

impl Ctx<'_, '_> {
    fn pos(&self, node: roxmltree::Node) -> Pos {
        let byte = node.range().start;
        Pos {
            byte,
            line: self.doc.text_pos_at(byte).row,
        }
    }

    fn err(&self, node: roxmltree::Node, element: &str, message: impl Into<String>) -> UrdfError {
        UrdfError::Element {
            at: self.pos(node),
            element: element.to_string(),
            message: message.into(),
        }
    }

    fn attr<'n>(
        &self,
        node: roxmltree::Node<'n, '_>,
        what: &str,
        name: &str,
    ) -> Result<&'n str, UrdfError> {
        node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                what,
                format!("<{}> has no '{name}'", node.tag_name().name()),
            )
        })
    }

    /// `n` finite numbers separated by white space.
    fn numbers<const N: usize>(
        &self,
        node: roxmltree::Node,
        what: &str,
        name: &str,
        text: &str,
    ) -> Result<[f64; N], UrdfError> {
        let mut out = [0.0; N];
        let mut k = 0;
        for tok in text.split_whitespace() {
            if k == N {
                return Err(self.err(
                    node,
                    what,
                    format!("{name}=\"{text}\": expected {N} numbers, got more"),
                ));
            }
            let x: f64 = tok
                .parse()
                .map_err(|_| self.err(node, what, format!("{name}: '{tok}' is not a number")))?;
            if !x.is_finite() {
                return Err(self.err(
                    node,
                    what,
                    format!("{name}: '{tok}' is not a finite number"),
                ));
            }
            out[k] = x;
            k += 1;
        }
        if k != N {
            return Err(self.err(
                node,
                what,
                format!("{name}=\"{text}\": expected {N} numbers, got {k}"),
            ));
        }
        Ok(out)
    }

    fn number(&self, node: roxmltree::Node, what: &str, name: &str) -> Result<f64, UrdfError> {
        let text = self.attr(node, what, name)?;
        Ok(self.numbers::<1>(node, what, name, text)?[0])
    }

    /// `<origin xyz rpy>` among `parent`'s children; identity when absent.
    fn origin(&self, parent: roxmltree::Node, what: &str) -> Result<Isometry3<f64>, UrdfError> {
        let mut found = None;
        for o in parent.children().filter(|c| c.has_tag_name("origin")) {
            if found.is_some() {
                return Err(self.err(o, what, "more than one <origin>"));
            }
            found = Some(o);
        }
        let Some(o) = found else {
            return Ok(Isometry3::identity());
        };
        let what = format!("{what} <origin>");
        let xyz = match o.attribute("xyz") {
            Some(t) => self.numbers::<3>(o, &what, "xyz", t)?,
            None => [0.0; 3],
        };
        let rpy = match o.attribute("rpy") {
            Some(t) => self.numbers::<3>(o, &what, "rpy", t)?,
            None => [0.0; 3],
        };
        Ok(isometry(xyz, rpy))
    }
}

/// The transform of URDF `xyz` and `rpy` (fixed axes: roll about x, then
/// pitch about y, then yaw about z, so `R = Rz(yaw)·Ry(pitch)·Rx(roll)`).
pub fn isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn element_name(ctx: &Ctx, node: roxmltree::Node, kind: &str) -> Result<String, UrdfError> {
    let name = ctx.attr(node, kind, "name")?;
    if name.is_empty() {
        return Err(ctx.err(node, kind, "empty name"));
    }
    Ok(name.to_string())
}

fn geometry(ctx: &Ctx, coll: roxmltree::Node, what: &str) -> Result<Geometry, UrdfError> {
    let mut geoms = coll.children().filter(|c| c.has_tag_name("geometry"));
    let g = geoms
        .next()
        .ok_or_else(|| ctx.err(coll, what, "<collision> has no <geometry>"))?;
    if let Some(extra) = geoms.next() {
        return Err(ctx.err(extra, what, "more than one <geometry>"));
    }
    let mut shapes = g.children().filter(|c| c.is_element());
    let s = shapes
        .next()
        .ok_or_else(|| ctx.err(g, what, "<geometry> is empty"))?;
    if let Some(extra) = shapes.next() {
        return Err(ctx.err(extra, what, "<geometry> holds more than one shape"));
    }
    let tag = s.tag_name().name();
    let what = format!("{what} <{tag}>");
    let non_negative = |name: &str| -> Result<f64, UrdfError> {
        let x = ctx.number(s, &what, name)?;
        if x < 0.0 {
            return Err(ctx.err(s, &what, format!("{name} {x} is negative")));
        }
        Ok(x)
    };
    Ok(match tag {
        "mesh" => {
            let filename = ctx.attr(s, &what, "filename")?.to_string();
            if filename.is_empty() {
                return Err(ctx.err(s, &what, "empty filename"));
            }
            let scale = match s.attribute("scale") {
                Some(t) => ctx.numbers::<3>(s, &what, "scale", t)?,
                None => [1.0; 3],
            };
            Geometry::Mesh { filename, scale }
        }
        "box" => {
            let size = ctx.numbers::<3>(s, &what, "size", ctx.attr(s, &what, "size")?)?;
            if let Some(k) = size.iter().position(|&x| x < 0.0) {
                return Err(ctx.err(s, &what, format!("size[{k}] {} is negative", size[k])));
            }
            Geometry::Box { size }
        }
        "cylinder" => Geometry::Cylinder {
            radius: non_negative("radius")?,
            length: non_negative("length")?,
        },
        "sphere" => Geometry::Sphere {
            radius: non_negative("radius")?,
        },
        other => {
            return Err(ctx.err(
                s,
                &what,
                format!("<{other}> is not a URDF shape (mesh, box, cylinder, sphere)"),
            ));
        }
    })
}

fn link(ctx: &Ctx, node: roxmltree::Node) -> Result<Link, UrdfError> {
    let name = element_name(ctx, node, "link")?;
    let mut collisions = Vec::new();
    for (k, c) in node
        .children()
        .filter(|c| c.has_tag_name("collision"))
        .enumerate()
    {
        let what = format!("link '{name}' <collision> {k}");
        collisions.push(Collision {
            origin: ctx.origin(c, &what)?,
            geometry: geometry(ctx, c, &what)?,
            at: ctx.pos(c),
        });
    }
    Ok(Link {
        name,
        collisions,
        at: ctx.pos(node),
    })
}

fn joint(ctx: &Ctx, node: roxmltree::Node) -> Result<Joint, UrdfError> {
    let name = element_name(ctx, node, "joint")?;
    let what = format!("joint '{name}'");
    let kind = match ctx.attr(node, &what, "type")? {
        "fixed" => JointKind::Fixed,
        "revolute" => JointKind::Revolute,
        "continuous" => JointKind::Continuous,
        "prismatic" => JointKind::Prismatic,
        "floating" => JointKind::Floating,
        "planar" => JointKind::Planar,
        other => {
            return Err(ctx.err(
                node,
                &what,
                format!("type '{other}' is not a URDF joint type"),
            ));
        }
    };
    let one = |tag: &str| -> Result<Option<roxmltree::Node>, UrdfError> {
        let mut it = node.children().filter(|c| c.has_tag_name(tag));
        let first = it.next();
        if let Some(extra) = it.next() {
            return Err(ctx.err(extra, &what, format!("more than one <{tag}>")));
        }
        Ok(first)
    };
    let link_of = |tag: &str| -> Result<String, UrdfError> {
        let n = one(tag)?.ok_or_else(|| ctx.err(node, &what, format!("no <{tag}>")))?;
        let l = ctx.attr(n, &format!("{what} <{tag}>"), "link")?;
        if l.is_empty() {
            return Err(ctx.err(n, &what, format!("<{tag}> names no link")));
        }
        Ok(l.to_string())
    };
    let parent = link_of("parent")?;
    let child = link_of("child")?;
    let origin = ctx.origin(node, &what)?;
    let axis = match one("axis")? {
        Some(a) => {
            let w = format!("{what} <axis>");
            let v = ctx.numbers::<3>(a, &w, "xyz", ctx.attr(a, &w, "xyz")?)?;
            let v = Vector3::from(v);
            let n = v.norm();
            if n <= 1e-9 {
                return Err(ctx.err(a, &w, "xyz is the zero vector"));
            }
            v / n
        }
        None => Vector3::x(),
    };
    let limit = match one("limit")? {
        Some(l) => {
            let w = format!("{what} <limit>");
            let opt = |name: &str| -> Result<Option<f64>, UrdfError> {
                match l.attribute(name) {
                    Some(t) => Ok(Some(ctx.numbers::<1>(l, &w, name, t)?[0])),
                    None => Ok(None),
                }
            };
            let lower = opt("lower")?.unwrap_or(0.0);
            let upper = opt("upper")?.unwrap_or(0.0);
            let velocity = opt("velocity")?;
            if lower > upper {
                return Err(ctx.err(l, &w, format!("lower {lower} is above upper {upper}")));
            }
            if let Some(v) = velocity
                && v < 0.0
            {
                return Err(ctx.err(l, &w, format!("velocity {v} is negative")));
            }
            Some(Limit {
                lower,
                upper,
                velocity,
            })
        }
        None => None,
    };
    Ok(Joint {
        name,
        kind,
        parent,
        child,
        origin,
        axis,
        limit,
        at: ctx.pos(node),
    })
}

impl Urdf {
    /// Parses URDF text. Names must be unique among links and among
    /// joints; that every joint names existing links, and the tree's shape,
    /// are checked by the chain (`chain::Chain::new`).
    pub fn parse(text: &str) -> Result<Self, UrdfError> {
        if text.len() > MAX_URDF_BYTES {
            return Err(UrdfError::TooLarge { bytes: text.len() });
        }
        let opt = roxmltree::ParsingOptions {
            allow_dtd: false,
            nodes_limit: MAX_NODES,
            ..roxmltree::ParsingOptions::default()
        };
        let doc =
            roxmltree::Document::parse_with_options(text, opt).map_err(|e| UrdfError::Xml {
                message: e.to_string(),
            })?;
        let ctx = Ctx { doc: &doc };
        let root = doc.root_element();
        if !root.has_tag_name("robot") {
            return Err(ctx.err(
                root,
                "root element",
                format!("<{}> is not <robot>", root.tag_name().name()),
            ));
        }
        let name = root.attribute("name").unwrap_or("").to_string();
        let mut links: Vec<Link> = Vec::new();
        let mut joints: Vec<Joint> = Vec::new();
        for node in root.children().filter(|c| c.is_element()) {
            match node.tag_name().name() {
                "link" => {
                    let l = link(&ctx, node)?;
                    if let Some(first) = links.iter().find(|o| o.name == l.name) {
                        return Err(ctx.err(
                            node,
                            &format!("link '{}'", l.name),
                            format!("name used twice (first at {})", first.at),
                        ));
                    }
                    links.push(l);
                }
                "joint" => {
                    let j = joint(&ctx, node)?;
                    if let Some(first) = joints.iter().find(|o| o.name == j.name) {
                        return Err(ctx.err(
                            node,
                            &format!("joint '{}'", j.name),
                            format!("name used twice (first at {})", first.at),
                        ));
                    }
                    joints.push(j);
                }
                _ => {}
            }
        }
        if links.is_empty() {
            return Err(ctx.err(root, "robot", "no <link>"));
        }
        Ok(Urdf {
            name,
            links,
            joints,
        })
    }

    /// Reads a URDF file of at most [`MAX_URDF_BYTES`] and parses it.
    pub fn read(path: &std::path::Path) -> Result<Self, crate::Error> {
        let bytes = crate::read_capped(path, MAX_URDF_BYTES)?;
        let text = String::from_utf8(bytes).map_err(|e| crate::Error::File {
            path: path.to_path_buf(),
            message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })?;
        Self::parse(&text).map_err(|e| crate::Error::Urdf {
            path: path.to_path_buf(),
            error: e,
        })
    }

    /// The link named `name`.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"<?xml version="1.0"?>
<robot name="r">
  <link name="a"><collision><origin xyz="0 0 0.1" rpy="0 0 1.5707963267948966"/>
    <geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 2 3" rpy="0 0 0"/><axis xyz="0 0 2"/>
    <limit lower="-1" upper="1" velocity="2" effort="3"/></joint>
</robot>"#;

    #[test]
    fn small_urdf_parses() {
        let u = Urdf::parse(SMALL).unwrap();
        assert_eq!(u.name, "r");
        assert_eq!(u.links.len(), 2);
        let c = &u.links[0].collisions[0];
        assert_eq!(
            c.geometry,
            Geometry::Box {
                size: [0.1, 0.2, 0.3]
            }
        );
        let p = c.origin * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((p - nalgebra::Point3::new(0.0, 1.0, 0.1)).norm() < 1e-12);
        let j = &u.joints[0];
        assert_eq!(j.kind, JointKind::Revolute);
        assert_eq!(j.axis, Vector3::z());
        assert_eq!(j.limit.unwrap().velocity, Some(2.0));
        assert_eq!(j.at.line, 6);
    }

    #[test]
    fn rpy_is_fixed_axis_roll_pitch_yaw() {
        // Rz(yaw)·Ry(pitch)·Rx(roll) applied to x: roll leaves it, pitch
        // π/2 sends it to -z, yaw then leaves -z.
        let t = isometry([0.0; 3], [0.3, std::f64::consts::FRAC_PI_2, 0.7]);
        let x = t * Vector3::x();
        assert!((x - (-Vector3::z())).norm() < 1e-12, "{x}");
    }

    #[test]
    fn bad_input_names_the_element() {
        let cases: &[(&str, &str)] = &[
            (
                &SMALL.replace("xyz=\"1 2 3\"", "xyz=\"1 nan 3\""),
                "line 7: joint 'j' <origin>: xyz: 'nan' is not a finite number",
            ),
            (
                &SMALL.replace("xyz=\"1 2 3\"", "xyz=\"1 inf 3\""),
                "joint 'j' <origin>: xyz: 'inf' is not a finite number",
            ),
            (
                &SMALL.replace("rpy=\"0 0 0\"", "rpy=\"0 0\""),
                "joint 'j' <origin>: rpy=\"0 0\": expected 3 numbers, got 2",
            ),
            (
                &SMALL.replace(
                    "<box size=\"0.1 0.2 0.3\"/>",
                    "<box size=\"0.1 -0.2 0.3\"/>",
                ),
                "link 'a' <collision> 0 <box>: size[1] -0.2 is negative",
            ),
            (
                &SMALL.replace("<box size=\"0.1 0.2 0.3\"/>", "<capsule/>"),
                "<capsule> is not a URDF shape",
            ),
            (
                &SMALL.replace("type=\"revolute\"", "type=\"hinge\""),
                "joint 'j': type 'hinge' is not a URDF joint type",
            ),
            (
                &SMALL.replace("<child link=\"b\"/>", ""),
                "joint 'j': no <child>",
            ),
            (
                &SMALL.replace("lower=\"-1\"", "lower=\"2\""),
                "joint 'j' <limit>: lower 2 is above upper 1",
            ),
            (
                &SMALL.replace("<link name=\"b\"/>", "<link name=\"a\"/>"),
                "link 'a': name used twice (first at byte 41, line 3)",
            ),
            (
                &SMALL.replace("axis xyz=\"0 0 2\"", "axis xyz=\"0 0 0\""),
                "joint 'j' <axis>: xyz is the zero vector",
            ),
        ];
        for (text, want) in cases {
            let e = Urdf::parse(text).unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
        }
        assert!(matches!(Urdf::parse("<robot"), Err(UrdfError::Xml { .. })));
        let dtd =
            "<!DOCTYPE r [<!ENTITY a \"aaaa\">]><robot name=\"r\"><link name=\"&a;\"/></robot>";
        assert!(matches!(Urdf::parse(dtd), Err(UrdfError::Xml { .. })));
        let big = format!("<robot>{}</robot>", " ".repeat(MAX_URDF_BYTES));
        assert_eq!(
            Urdf::parse(&big).unwrap_err().to_string(),
            format!("URDF of {} bytes is larger than the 4 MiB read", big.len())
        );
    }
}
