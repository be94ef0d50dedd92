//! Collision geometry as triangles: STL files (binary and ASCII, read with
//! `stl_io`), the URDF's mesh paths, and boxes, cylinders and spheres as
//! polyhedra that enclose them.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3};

use crate::urdf::Geometry;

/// The largest STL file read, bytes (64 MiB: 1.3 million binary triangles).
/// The largest mesh here, the Robotiq FT300's, is 2.2 MB.
pub const MAX_STL_BYTES: usize = 64 << 20;

/// A triangle, metres.
pub type Triangle = [Point3<f64>; 3];

/// An STL that could not be read.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StlError {
    /// Fewer than the 84 bytes of a binary header and count, and not ASCII.
    TooShort {
        /// The file's size, bytes.
        bytes: usize,
    },
    /// A binary STL shorter than its triangle count says.
    Truncated {
        /// Triangles the header announces.
        count: u64,
        /// Bytes that needs (84 + 50 per triangle).
        needed: u64,
        /// Bytes there are.
        bytes: usize,
        /// The first triangle cut short (0-based).
        triangle: u64,
        /// Where it starts.
        byte: u64,
    },
    /// A binary STL with more bytes after its last triangle than padding.
    Trailing {
        /// Triangles the header announces.
        count: u64,
        /// Bytes after the last triangle.
        extra: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    NotFinite {
        /// 0-based triangle.
        triangle: usize,
        /// Where it starts (binary STL only).
        byte: Option<u64>,
    },
    /// No triangles at all.
    Empty,
    /// The ASCII reader's complaint, at a triangle.
    Ascii {
        /// 0-based triangle being read.
        triangle: usize,
        /// stl_io's description.
        message: String,
    },
}

impl fmt::Display for StlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StlError::TooShort { bytes } => write!(
                f,
                "{bytes} bytes: neither ASCII STL ('solid ...') nor a binary STL (84-byte header and count)"
            ),
            StlError::Truncated {
                count,
                needed,
                bytes,
                triangle,
                byte,
            } => write!(
                f,
                "truncated binary STL: the header says {count} triangles ({needed} bytes), the file has {bytes}; triangle {triangle} at byte {byte} is cut short"
            ),
            StlError::Trailing { count, extra } => write!(
                f,
                "binary STL: {extra} bytes after the {count} triangles the header announces (a wrong count?)"
            ),
            StlError::NotFinite { triangle, byte } => match byte {
                Some(b) => write!(
                    f,
                    "triangle {triangle} (byte {b}) has a coordinate that is not a finite number"
                ),
                None => write!(
                    f,
                    "triangle {triangle} has a coordinate that is not a finite number"
                ),
            },
            StlError::Empty => f.write_str("the mesh has no triangles"),
            StlError::Ascii { triangle, message } => {
                write!(f, "ASCII STL, triangle {triangle}: {message}")
            }
        }
    }
}

impl std::error::Error for StlError {}

/// Binary STL files may carry a few bytes of padding after the last
/// triangle; fewer than one triangle's worth is accepted.
const MAX_PADDING: usize = 49;

/// Parses STL bytes, binary or ASCII, into triangles (coordinates as
/// written, f32 widened to f64). A file starting with `solid ` whose size is
/// exactly that of a binary STL with the count in its header is binary
/// (exporters write `solid` into binary headers too).
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<Triangle>, StlError> {
    let binary_size = |b: &[u8]| -> Option<(u64, u64)> {
        if b.len() < 84 {
            return None;
        }
        let count = u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as u64;
        Some((count, 84 + 50 * count))
    };
    let looks_ascii = bytes.starts_with(b"solid ");
    let exact_binary = binary_size(bytes).is_some_and(|(_, n)| {
        let len = bytes.len() as u64;
        len >= n && len - n <= MAX_PADDING as u64
    });
    let out = if looks_ascii && !exact_binary {
        triangles(bytes, |_| None)?
    } else {
        let Some((count, needed)) = binary_size(bytes) else {
            return Err(StlError::TooShort { bytes: bytes.len() });
        };
        let len = bytes.len() as u64;
        if len < needed {
            let triangle = (len.saturating_sub(84)) / 50;
            return Err(StlError::Truncated {
                count,
                needed,
                bytes: bytes.len(),
                triangle,
                byte: 84 + 50 * triangle,
            });
        }
        if len - needed > MAX_PADDING as u64 {
            return Err(StlError::Trailing {
                count,
                extra: (len - needed) as usize,
            });
        }
        // stl_io decides ASCII on a leading "solid ": hide it from the
        // probe in a binary file (the header is free text).
        let mut owned;
        let body: &[u8] = if looks_ascii {
            owned = bytes[..needed as usize].to_vec();
            owned[0] = 0;
            &owned
        } else {
            &bytes[..needed as usize]
        };
        // The size was checked: a read error here would be stl_io's bug.
        triangles(body, |k| Some(84 + 50 * k as u64))?
    };
    if out.is_empty() {
        return Err(StlError::Empty);
    }
    Ok(out)
}

/// Every triangle stl_io reads from `body`, each checked finite; `byte`
/// gives a triangle's offset in the file where the format has one.
fn triangles(body: &[u8], byte: impl Fn(usize) -> Option<u64>) -> Result<Vec<Triangle>, StlError> {
    let mut cur = std::io::Cursor::new(body);
    let reader = stl_io::create_stl_reader(&mut cur).map_err(|e| StlError::Ascii {
        triangle: 0,
        message: e.to_string(),
    })?;
    let mut out = Vec::new();
    for (k, t) in reader.enumerate() {
        let t = t.map_err(|e| StlError::Ascii {
            triangle: k,
            message: e.to_string(),
        })?;
        let tri: Triangle = t
            .vertices
            .map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64));
        if tri.iter().any(|p| !p.coords.iter().all(|x| x.is_finite())) {
            return Err(StlError::NotFinite {
                triangle: k,
                byte: byte(k),
            });
        }
        out.push(tri);
    }
    Ok(out)
}

/// Where the URDF's mesh file names point: `package://NAME/REST` is
/// `ROOT/REST` (the package root is the folder of package NAME) or, when
/// that does not exist, `ROOT/NAME/REST` (a folder holding packages);
/// `file://PATH` is PATH; anything else is a path relative to the URDF's
/// folder (or absolute).
#[derive(Clone, Debug)]
pub struct MeshPaths {
    /// The URDF file's folder.
    pub urdf_dir: PathBuf,
    /// `--package-root`; the URDF's folder when not given.
    pub package_root: PathBuf,
}

impl MeshPaths {
    /// The file a mesh `filename` names, or why there is none.
    pub fn resolve(&self, filename: &str) -> Result<PathBuf, String> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (pkg, tail) = rest.split_once('/').unwrap_or((rest, ""));
            if tail.is_empty() {
                return Err(format!("'{filename}' names no file inside package '{pkg}'"));
            }
            let direct = self.package_root.join(tail);
            if direct.is_file() {
                return Ok(direct);
            }
            let nested = self.package_root.join(pkg).join(tail);
            if nested.is_file() {
                return Ok(nested);
            }
            return Err(format!(
                "'{filename}': no file at {} or {} (is --package-root {} right?)",
                direct.display(),
                nested.display(),
                self.package_root.display()
            ));
        }
        let path = if let Some(p) = filename.strip_prefix("file://") {
            PathBuf::from(p)
        } else if filename.contains("://") {
            return Err(format!(
                "'{filename}': only package://, file:// and plain paths are read"
            ));
        } else {
            PathBuf::from(filename)
        };
        let path = if path.is_absolute() {
            path
        } else {
            self.urdf_dir.join(path)
        };
        if path.is_file() {
            Ok(path)
        } else {
            Err(format!("'{filename}': no file at {}", path.display()))
        }
    }
}

/// Reads and parses an STL file of at most [`MAX_STL_BYTES`].
pub fn read_stl(path: &Path) -> Result<Vec<Triangle>, crate::Error> {
    let bytes = crate::read_capped(path, MAX_STL_BYTES)?;
    parse_stl(&bytes).map_err(|e| crate::Error::Stl {
        path: path.to_path_buf(),
        error: e,
    })
}

/// Segments of the polygons that stand in for round primitives. The
/// polygons circumscribe the circle or sphere, so the polyhedron encloses it.
const ROUND_SEGMENTS: usize = 48;

/// The triangles of a primitive (box, cylinder, sphere) in its own frame,
/// enclosing it: boxes exactly, cylinders and spheres by circumscribed polyhedra.
pub fn primitive(g: &Geometry) -> Option<Vec<Triangle>> {
    let p = Point3::new;
    match *g {
        Geometry::Box { size } => {
            let h = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
            let c = |i: usize| {
                p(
                    if i & 1 == 0 { -h[0] } else { h[0] },
                    if i & 2 == 0 { -h[1] } else { h[1] },
                    if i & 4 == 0 { -h[2] } else { h[2] },
                )
            };
            let quads = [
                [0, 1, 3, 2],
                [4, 6, 7, 5],
                [0, 4, 5, 1],
                [2, 3, 7, 6],
                [0, 2, 6, 4],
                [1, 5, 7, 3],
            ];
            Some(
                quads
                    .iter()
                    .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
                    .collect(),
            )
        }
        Geometry::Cylinder { radius, length } => {
            let n = ROUND_SEGMENTS;
            let rr = radius / (std::f64::consts::PI / n as f64).cos();
            let ring = |z: f64| -> Vec<Point3<f64>> {
                (0..n)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / n as f64;
                        p(rr * a.cos(), rr * a.sin(), z)
                    })
                    .collect()
            };
            let (lo, hi) = (ring(-length / 2.0), ring(length / 2.0));
            let (cl, ch) = (p(0.0, 0.0, -length / 2.0), p(0.0, 0.0, length / 2.0));
            let mut t = Vec::with_capacity(4 * n);
            for k in 0..n {
                let m = (k + 1) % n;
                t.push([lo[k], lo[m], hi[m]]);
                t.push([lo[k], hi[m], hi[k]]);
                t.push([cl, lo[m], lo[k]]);
                t.push([ch, hi[k], hi[m]]);
            }
            Some(t)
        }
        Geometry::Sphere { radius } => {
            // A UV sphere: n/2 bands of n segments, vertices on a sphere of
            // radius R; every face plane is then at least R·cos(θ) from the
            // centre (θ the largest angle from a face's normal to its
            // vertices), so R = radius / min cos θ encloses the sphere.
            let n = ROUND_SEGMENTS;
            let bands = n / 2;
            let unit = |i: usize, k: usize| -> Point3<f64> {
                let th = std::f64::consts::PI * i as f64 / bands as f64;
                let ph = std::f64::consts::TAU * k as f64 / n as f64;
                p(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
            };
            let mut faces = Vec::new();
            for i in 0..bands {
                for k in 0..n {
                    let m = (k + 1) % n;
                    let (a, b, c, d) = (unit(i, k), unit(i, m), unit(i + 1, m), unit(i + 1, k));
                    if i > 0 {
                        faces.push([a, b, c]);
                    }
                    if i + 1 < bands {
                        faces.push([a, c, d]);
                    }
                }
            }
            let mut min_cos: f64 = 1.0;
            for f in &faces {
                let nrm = (f[1] - f[0]).cross(&(f[2] - f[0])).normalize();
                for v in f {
                    min_cos = min_cos.min(nrm.dot(&v.coords).abs());
                }
            }
            let s = radius / min_cos;
            Some(
                faces
                    .iter()
                    .map(|f| f.map(|v| Point3::from(v.coords * s)))
                    .collect(),
            )
        }
        Geometry::Mesh { .. } => None,
    }
}

/// The triangles of one collision element in the link frame: the mesh read
/// and scaled, or the primitive, moved by the element's origin.
pub fn collision_triangles(
    g: &Geometry,
    origin: &Isometry3<f64>,
    paths: &MeshPaths,
) -> Result<Vec<Triangle>, String> {
    let local = match g {
        Geometry::Mesh { filename, scale } => {
            let path = paths.resolve(filename)?;
            let tris = read_stl(&path).map_err(|e| e.to_string())?;
            tris.into_iter()
                .map(|t| t.map(|v| Point3::new(v.x * scale[0], v.y * scale[1], v.z * scale[2])))
                .collect()
        }
        other => primitive(other).unwrap_or_default(),
    };
    Ok(local.into_iter().map(|t| t.map(|v| origin * v)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary(tris: &[[[f32; 3]; 3]], header: &[u8]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b[..header.len()].copy_from_slice(header);
        b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend_from_slice(&[0u8; 12]);
            for v in t {
                for x in v {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0, 0]);
        }
        b
    }

    const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    #[test]
    fn binary_and_ascii_read_alike() {
        let b = binary(&[TRI, TRI], b"binary");
        let t = parse_stl(&b).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[0][1], Point3::new(1.0, 0.0, 0.0));
        // A binary header that starts with "solid " is still binary.
        let s = binary(&[TRI], b"solid exported by a CAD tool");
        assert_eq!(parse_stl(&s).unwrap().len(), 1);
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        assert_eq!(parse_stl(ascii.as_bytes()).unwrap(), t[..1]);
    }

    #[test]
    fn bad_stl_is_one_clear_error() {
        let b = binary(&[TRI, TRI, TRI], b"x");
        let cut = &b[..b.len() - 10];
        assert_eq!(
            parse_stl(cut).unwrap_err().to_string(),
            "truncated binary STL: the header says 3 triangles (234 bytes), the file has 224; triangle 2 at byte 184 is cut short"
        );
        assert_eq!(parse_stl(&binary(&[], b"x")).unwrap_err(), StlError::Empty);
        assert_eq!(
            parse_stl(b"abc").unwrap_err(),
            StlError::TooShort { bytes: 3 }
        );
        let mut nan = binary(&[TRI, TRI], b"x");
        nan[84 + 50 + 12 + 4..84 + 50 + 12 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(
            parse_stl(&nan).unwrap_err().to_string(),
            "triangle 1 (byte 134) has a coordinate that is not a finite number"
        );
        let mut long = binary(&[TRI], b"x");
        long.extend_from_slice(&[0u8; 50]);
        assert!(matches!(
            parse_stl(&long),
            Err(StlError::Trailing { extra: 50, .. })
        ));
        let e = parse_stl(b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n").unwrap_err();
        assert!(matches!(e, StlError::Ascii { triangle: 0, .. }), "{e}");
        assert!(parse_stl(b"solid t\nendsolid t\n").unwrap_err() == StlError::Empty);
    }

    #[test]
    fn primitives_enclose_their_shape() {
        use crate::geom::point_in_convex;
        for g in [
            Geometry::Cylinder {
                radius: 0.05,
                length: 0.2,
            },
            Geometry::Sphere { radius: 0.07 },
            Geometry::Box {
                size: [0.1, 0.2, 0.3],
            },
        ] {
            let t = primitive(&g).unwrap();
            // Points on the true surface are inside the (convex) polyhedron.
            for k in 0..500 {
                let a = k as f64 * 0.731;
                let b = k as f64 * 0.377;
                let s = match g {
                    Geometry::Cylinder { radius, length } => {
                        Point3::new(radius * a.cos(), radius * a.sin(), length / 2.0 * b.sin())
                    }
                    Geometry::Sphere { radius } => Point3::new(
                        radius * b.sin() * a.cos(),
                        radius * b.sin() * a.sin(),
                        radius * b.cos(),
                    ),
                    Geometry::Box { size } => Point3::new(
                        size[0] / 2.0 * a.sin().signum(),
                        size[1] / 2.0 * b.sin(),
                        size[2] / 2.0 * a.cos(),
                    ),
                    _ => unreachable!(),
                };
                assert!(point_in_convex(&t, &s, 1e-12), "{g:?}: {s}");
            }
        }
    }

    #[test]
    fn mesh_paths_resolve_like_ros() {
        let dir = std::env::temp_dir().join(format!("urplan-model-paths-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("pkg/meshes")).unwrap();
        std::fs::write(dir.join("pkg/meshes/a.stl"), b"x").unwrap();
        let paths = MeshPaths {
            urdf_dir: dir.join("pkg"),
            package_root: dir.join("pkg"),
        };
        assert_eq!(
            paths.resolve("package://pkg/meshes/a.stl").unwrap(),
            dir.join("pkg/meshes/a.stl")
        );
        assert_eq!(
            paths.resolve("meshes/a.stl").unwrap(),
            dir.join("pkg/meshes/a.stl")
        );
        let abs = format!("file://{}", dir.join("pkg/meshes/a.stl").display());
        assert_eq!(paths.resolve(&abs).unwrap(), dir.join("pkg/meshes/a.stl"));
        let holding = MeshPaths {
            urdf_dir: dir.clone(),
            package_root: dir.clone(),
        };
        assert_eq!(
            holding.resolve("package://pkg/meshes/a.stl").unwrap(),
            dir.join("pkg/meshes/a.stl")
        );
        assert!(
            paths
                .resolve("package://pkg/meshes/b.stl")
                .unwrap_err()
                .contains("no file at")
        );
        assert!(
            paths
                .resolve("http://x/a.stl")
                .unwrap_err()
                .contains("only package://")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
