//! The files that show a quad layout: `layout.obj`, `patches.ply` and `preview.png`,
//! built in memory so that a run writes nothing until everything is computed.

use dualloops::facade::{Delivered, arc_vertices};
use dualloops::field::CrossField;
use dualloops::mesh::io::{ObjWriter, PlyWriter};
use dualloops::preview::{PreviewOptions, Scene, render_png};
use dualloops::{DVec3, Layouts, TriMesh};

use crate::error::CliError;
use crate::field;

/// The colour of triangles in no patch: dark, so that gaps in the layout stand out.
const UNASSIGNED_COLOUR: [u8; 3] = [90, 90, 90];

/// Size of the patch palette; patches with this many differently coloured neighbours
/// get a colour of their own off the palette.
const PALETTE_SIZE: usize = 12;

/// `layout.obj`: the refined surfaces' triangles grouped `g patch_N` (then
/// `g unassigned` for triangles in no patch, if any), the arcs as `l` polylines in
/// `o arcs` (on the surface's own vertices for the initial embedding, on points of their
/// own for the optimized one), and the nodes as `p` points in `o nodes`. With several
/// components, the patches are numbered on from one component to the next.
pub fn layout_obj(layouts: &Layouts) -> Vec<u8> {
    let parts: Vec<Delivered<'_>> = layouts.parts.iter().map(|p| p.output.delivered()).collect();
    let sum = |count: &dyn Fn(&Delivered<'_>) -> usize| parts.iter().map(count).sum::<usize>();
    let mut obj = ObjWriter::new();
    obj.comment(&format!(
        "quad layout: {} patches, {} arcs, {} nodes ({} irregular); valid: {}\n\
         surface: {} vertices, {} triangles (every input triangle split in 4)",
        sum(&|d| d.layout.patches.len()),
        sum(&|d| d.layout.arcs.len()),
        sum(&|d| d.layout.nodes.len()),
        sum(&|d| d.layout.irregular_nodes()),
        parts.iter().all(|d| d.layout.checks.valid),
        sum(&|d| d.layout.mesh.n_vertices()),
        sum(&|d| d.layout.mesh.n_faces()),
    ));
    if parts.len() > 1 {
        obj.comment(&format!(
            "{} connected components, each laid out on its own; patches numbered on from one \
             to the next",
            parts.len()
        ));
    }
    let proxy_faces: usize = layouts
        .parts
        .iter()
        .filter_map(|p| p.output.proxy.as_ref())
        .map(|p| p.mesh.n_faces())
        .sum();
    if proxy_faces > 0 {
        let points = if parts.iter().any(|d| d.optimized.is_some()) {
            "the arcs and nodes lie on the input"
        } else {
            "so do the arcs and nodes"
        };
        obj.comment(&format!(
            "laid out on a working proxy of the input ({proxy_faces} triangles, remeshed): the \
             triangles here are the proxy's, split; {points}"
        ));
    }
    if parts.iter().any(|d| d.optimized.is_some()) {
        obj.comment(
            "optimized (paper 5.4): the nodes and arcs where the relaxation of the quad mesh \
             refined from the layout put them, the triangles by the optimized patch they lie in",
        );
    }
    let bases: Vec<u32> = parts
        .iter()
        .map(|d| obj.vertices(d.layout.mesh.positions()))
        .collect();
    let mut unassigned_all = Vec::new();
    let mut first_patch = 0;
    for (d, &base) in parts.iter().zip(&bases) {
        let mesh = &d.layout.mesh;
        let (patch_faces, unassigned) = faces_by_patch(*d);
        for (p, faces) in patch_faces.iter().enumerate() {
            // Every patch gets its group, even an empty one, so that group N is patch N.
            obj.group(&format!("patch_{}", first_patch + p));
            for &f in faces {
                obj.face(&mesh.triangle(f).map(|v| base + v));
            }
        }
        first_patch += patch_faces.len();
        unassigned_all.extend(
            unassigned
                .iter()
                .map(|&f| mesh.triangle(f).map(|v| base + v)),
        );
    }
    if !unassigned_all.is_empty() {
        obj.group("unassigned");
        for t in &unassigned_all {
            obj.face(t);
        }
    }
    obj.object("arcs");
    for (d, &base) in parts.iter().zip(&bases) {
        match d.optimized {
            None => {
                for a in 0..d.layout.arcs.len() {
                    let ids: Vec<u32> = arc_vertices(d.layout, a)
                        .iter()
                        .map(|&v| base + v)
                        .collect();
                    obj.polyline(&ids);
                }
            }
            Some(o) => {
                for line in &o.arcs {
                    let first = obj.vertices(line);
                    let ids: Vec<u32> = (first..first + line.len() as u32).collect();
                    obj.polyline(&ids);
                }
            }
        }
    }
    obj.object("nodes");
    for (d, &base) in parts.iter().zip(&bases) {
        match d.optimized {
            None => {
                for node in &d.layout.nodes {
                    obj.point(base + node.vertex);
                }
            }
            Some(o) => {
                let first = obj.vertices(&o.nodes);
                for k in 0..o.nodes.len() as u32 {
                    obj.point(first + k);
                }
            }
        }
    }
    obj.finish()
}

/// `patches.ply`: the refined surface (all components, [`joined_surface`]) with a
/// per-face `patch` id (−1 for none) and the preview's per-face colour.
pub fn patches_ply(
    mesh: &TriMesh,
    face_patch: &[i32],
    patches: usize,
    face_colours: &[[u8; 3]],
) -> std::io::Result<Vec<u8>> {
    PlyWriter::new(mesh)
        .comment(&format!(
            "dualloops quad layout: {patches} patches; face property patch is -1 outside every patch"
        ))
        .face_property_i32("patch", face_patch)
        .face_colors(face_colours)
        .to_bytes()
}

/// `preview.png`: the refined surface coloured by patch, the arcs in black, the
/// singularities as dots.
pub fn layout_preview(
    mesh: &TriMesh,
    face_colours: &[[u8; 3]],
    arcs: &[Vec<DVec3>],
    fields: &[&CrossField],
) -> Result<Vec<u8>, CliError> {
    let polylines = arcs
        .iter()
        .map(|points| (points.clone(), [0, 0, 0], 2.0))
        .collect();
    let scene = Scene {
        mesh: Some(mesh),
        face_colors: Some(face_colours),
        polylines,
        points: fields
            .iter()
            .flat_map(|f| field::singularity_points(f))
            .collect(),
    };
    render_png(&scene, &PreviewOptions::default()).map_err(|e| CliError::Stage {
        stage: "preview",
        message: e.to_string(),
    })
}

/// A colour per triangle of [`joined_surface`]: each component coloured on its own
/// ([`face_colours`]; components share no edge, so their colours cannot clash).
pub fn joined_face_colours(layouts: &Layouts) -> Vec<[u8; 3]> {
    layouts
        .parts
        .iter()
        .flat_map(|p| face_colours(p.output.delivered()))
        .collect()
}

/// A colour per refined triangle: its patch's colour (see [`patch_colours`]), or
/// [`UNASSIGNED_COLOUR`].
pub fn face_colours(delivered: Delivered<'_>) -> Vec<[u8; 3]> {
    let colours = patch_colours(delivered);
    (0..delivered.layout.mesh.n_faces())
        .map(|f| {
            delivered
                .patch_of(f)
                .map_or(UNASSIGNED_COLOUR, |p| colours[p])
        })
        .collect()
}

/// A colour per patch, different from the colours of the patches it shares an edge
/// with: a greedy colouring over patch adjacency with a palette of light, moderately
/// saturated hues. Each patch starts its search at a different palette entry so that
/// the palette is used evenly instead of a checkerboard of the first two colours.
fn patch_colours(delivered: Delivered<'_>) -> Vec<[u8; 3]> {
    let n = delivered.layout.patches.len();
    let neighbours = patch_adjacency(delivered);
    let palette: Vec<[u8; 3]> = (0..PALETTE_SIZE).map(golden_hue).collect();
    let mut choice: Vec<Option<usize>> = vec![None; n];
    let mut colours = Vec::with_capacity(n);
    for p in 0..n {
        let taken: Vec<usize> = neighbours[p].iter().filter_map(|&q| choice[q]).collect();
        let free = (0..PALETTE_SIZE)
            .map(|k| (p + k) % PALETTE_SIZE)
            .find(|k| !taken.contains(k));
        choice[p] = free;
        // With every palette entry around it, a patch takes a hue of its own.
        colours.push(free.map_or_else(|| golden_hue(PALETTE_SIZE + p), |k| palette[k]));
    }
    colours
}

/// For every patch, the patches it shares a surface edge with (sorted, no repeats).
fn patch_adjacency(delivered: Delivered<'_>) -> Vec<Vec<usize>> {
    let mesh = &delivered.layout.mesh;
    let mut neighbours = vec![Vec::new(); delivered.layout.patches.len()];
    for h in 0..mesh.n_halfedges() as u32 {
        let Some(t) = mesh.twin(h) else { continue };
        let a = delivered.patch_of(mesh.face(h) as usize);
        let b = delivered.patch_of(mesh.face(t) as usize);
        if let (Some(a), Some(b)) = (a, b)
            && a != b
        {
            neighbours[a].push(b);
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    neighbours
}

/// The refined triangles of each patch, and those in none.
fn faces_by_patch(delivered: Delivered<'_>) -> (Vec<Vec<u32>>, Vec<u32>) {
    let layout = delivered.layout;
    let mut patches = vec![Vec::new(); layout.patches.len()];
    let mut unassigned = Vec::new();
    for f in 0..layout.mesh.n_faces() {
        match delivered.patch_of(f) {
            Some(p) => patches[p].push(f as u32),
            None => unassigned.push(f as u32),
        }
    }
    (patches, unassigned)
}

/// The `i`-th colour of a golden-ratio walk around the hue circle: successive colours
/// are far apart in hue, and all are light enough for black arcs to show on them.
fn golden_hue(i: usize) -> [u8; 3] {
    const GOLDEN: f64 = 0.618_033_988_749_895;
    let hue = (0.12 + i as f64 * GOLDEN).fract();
    hsv_to_rgb(hue, 0.42, 0.97)
}

/// HSV (all in 0..1) to 8-bit RGB.
fn hsv_to_rgb(h: f64, s: f64, v: f64) -> [u8; 3] {
    let sector = (h * 6.0).rem_euclid(6.0);
    let c = v * s;
    let x = c * (1.0 - (sector % 2.0 - 1.0).abs());
    let (r, g, b) = match sector as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|t| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsv_primaries() {
        assert_eq!(hsv_to_rgb(0.0, 1.0, 1.0), [255, 0, 0]);
        assert_eq!(hsv_to_rgb(1.0 / 3.0, 1.0, 1.0), [0, 255, 0]);
        assert_eq!(hsv_to_rgb(2.0 / 3.0, 1.0, 1.0), [0, 0, 255]);
        assert_eq!(hsv_to_rgb(0.5, 0.0, 0.5), [128, 128, 128]);
    }

    #[test]
    fn palette_colours_differ() {
        let palette: Vec<_> = (0..PALETTE_SIZE).map(golden_hue).collect();
        for (i, a) in palette.iter().enumerate() {
            for b in &palette[i + 1..] {
                let d: i32 = a
                    .iter()
                    .zip(b)
                    .map(|(&x, &y)| (x as i32 - y as i32).abs())
                    .sum();
                assert!(d > 20, "{a:?} and {b:?} are too close");
            }
        }
    }
}
