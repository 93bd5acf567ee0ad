//! A scene's meshes: STL bytes (read by the caller: the engine opens no file) made into
//! checked surfaces in the container frame, with what the log says about where they came from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::surface::{Side, Surface, SurfaceErrorKind};
use crate::Vec3;

/// One mesh the walls are made of, named for logs.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedSurface {
    pub name: String,
    pub surface: Surface,
}

/// The meshes a scene names, loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// The cavity's surface (None: the box of `container.size`).
    pub cavity: Option<NamedSurface>,
    pub obstacles: Vec<NamedSurface>,
    pub sources: Vec<MeshSource>,
}

/// Where a mesh came from, for the log: a resumed run checks it is the same mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshSource {
    /// The scene key that names it.
    pub key: String,
    pub path: String,
    pub triangles: usize,
    /// FNV-1a 64 of the file's bytes, hex.
    pub digest: String,
    /// Triangles turned over to agree with their neighbours.
    pub flipped: usize,
    /// What the grains see: "inside", "outside" (an obstacle) or "both" (a sheet).
    pub side: String,
}

/// The triangles of an STL file, ASCII or binary, in its own units.
pub fn parse_stl(bytes: &[u8]) -> Result<Vec<[Vec3; 3]>, String> {
    // stl_io reads both encodings and welds nothing we rely on: Surface welds by coordinates
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(bytes))
        .map_err(|e| format!("is not a readable STL file (ASCII or binary): {e}"))?;
    let vertex = |i: usize| -> Result<Vec3, String> {
        let v = mesh
            .vertices
            .get(i)
            .ok_or_else(|| format!("a facet names vertex {i}, beyond the file's vertices"))?;
        Ok(Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
    };
    mesh.faces
        .iter()
        .map(|f| {
            Ok([
                vertex(f.vertices[0])?,
                vertex(f.vertices[1])?,
                vertex(f.vertices[2])?,
            ])
        })
        .collect()
}

/// FNV-1a 64 of `bytes`, hex: names a file by its content without a hashing dependency.
pub fn digest(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn stem(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.to_string())
}

/// Reads the mesh at `path` (key `key` of the scene) with `read`, scaled and moved.
pub(crate) fn load_one(
    key: &str,
    path: &str,
    scale: f64,
    offset: [f64; 3],
    side: Side,
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<(NamedSurface, MeshSource), SceneError> {
    let bad = |why: String| SceneError::Invalid {
        key: key.to_string(),
        why: format!("{path}: {why}"),
    };
    if !(scale.is_finite() && scale > 0.0) {
        return Err(SceneError::Invalid {
            key: key
                .replace(".mesh", ".scale")
                .replace("container.mesh", "container.scale"),
            why: format!("{scale} is not a positive number of m per mesh unit (0.001 for mm)"),
        });
    }
    let bytes = read(path).map_err(|e| bad(format!("cannot be read: {e}")))?;
    let raw = parse_stl(&bytes).map_err(bad)?;
    let offset = Vec3::from(offset);
    let placed: Vec<[Vec3; 3]> = raw.iter().map(|t| t.map(|p| p * scale + offset)).collect();
    let (surface, side) = match Surface::new(&placed, side, scale) {
        // an obstacle that encloses nothing is a sheet
        Err(e) if side == Side::Outside && e.kind == SurfaceErrorKind::Open => (
            Surface::new(&placed, Side::Both, scale).map_err(|e| bad(e.message))?,
            Side::Both,
        ),
        Err(e) => return Err(bad(e.message)),
        Ok(s) => (s, side),
    };
    let source = MeshSource {
        key: key.to_string(),
        path: path.to_string(),
        triangles: surface.facets.len(),
        digest: digest(&bytes),
        flipped: surface.flipped,
        side: match side {
            Side::Inside => "inside",
            Side::Outside => "outside",
            Side::Both => "both",
        }
        .into(),
    };
    Ok((
        NamedSurface {
            name: stem(path),
            surface,
        },
        source,
    ))
}

impl Geometry {
    /// Every closed surface's facets, oriented towards the grains.
    pub(crate) fn closed(&self) -> impl Iterator<Item = &Surface> {
        self.cavity
            .iter()
            .chain(&self.obstacles)
            .map(|s| &s.surface)
            .filter(|s| s.side != Side::Both)
    }
}
