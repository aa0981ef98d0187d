//! Minimal-loop searches kept for reuse while the obstacles they saw stay the same.
//!
//! A search's course depends on the obstacles only through the moves out of the vertices
//! it settles (those whose edges it scans): whether each is near a loop, and the passes
//! within the graph radius of it. A loop added or removed changes the passes at its own
//! vertices and the nearness within the radius of them, so a search none of whose
//! settled vertices lies within the radius of any loop added or removed since would run
//! exactly as before and find the same loop, provided it did not skip nodes as unable to
//! lead back to the start ([`super::ReturnClasses`]): a loop taken out anywhere may let
//! them lead back, so a kept search is valid only for its own loops and more. The
//! greedy repeats many searches (SIs share vertices, candidates are recomputed after
//! each step): those are answered from here.
//!
//! A search's result also depends on its bound only through a threshold: it finds its
//! minimal loop when the cost it sums for it (in `f32`) is below the bound, and nothing
//! otherwise. So a found loop answers any bound, and "nothing below b" any bound up to b.
//!
//! Without loops (feature curves only) the obstacles refuse moves whatever the front's
//! flags, so the search is a plain Dijkstra: its cost is the least of every admissible
//! closed path through the start, among them any path a search with loops can find
//! (each of its moves is allowed without them). That cost is a floor for the start: a
//! search whose bound is not above it finds nothing, and need not run.

use std::collections::HashMap;

use super::{BoundaryPath, Loop, Obstacles};
use crate::mesh::TriMesh;

/// Kept searches of one propagation graph, with obstacles built alike (the same
/// [`Obstacles::keep_apart`] and feature curves), answered for any set of obstacle loops.
#[derive(Debug, Clone)]
pub struct SearchCache {
    radius: u32,
    n_vertices: usize,
    /// The loops seen as obstacles, by their lifted vertex sequence, numbered.
    ids: HashMap<Vec<(u32, u8)>, u32>,
    /// Per loop number: the vertices within the radius of the loop, as a bit set.
    near: Vec<Vec<u64>>,
    /// Per lifted start 4 v + s: the last search from it.
    entries: HashMap<u32, Entry>,
    /// Per lifted start: no search from it sums a cost below this (the search without
    /// loops, see the module's documentation).
    floors: HashMap<u32, f32>,
    /// The settled vertices kept in `entries`, in all.
    kept: usize,
}

/// What a [`SearchCache`] knows of a search.
#[derive(Debug, Clone, PartialEq)]
pub enum Known {
    /// The search's result.
    Answer(Option<Loop>),
    /// Only that it finds nothing with a bound at or below this (`f32`, as the search
    /// compares); `-∞` when nothing is known.
    Floor(f32),
}

impl Known {
    /// Whether a search with `bound` is known to find nothing, from its floor.
    pub fn rules_out(&self, bound: f64) -> bool {
        matches!(self, Known::Floor(f) if threshold(bound) <= *f)
    }
}

/// A kept search.
#[derive(Debug, Clone)]
struct Entry {
    /// The obstacle loops it ran with (sorted numbers), or that it is known to be valid
    /// for.
    obstacles: Vec<u32>,
    outcome: Outcome,
    /// The vertices it settled, sorted.
    settled: Box<[u32]>,
}

#[derive(Debug, Clone)]
enum Outcome {
    /// The minimal loop, with the cost the search summed for it.
    Found(Loop, f32),
    /// No loop below this bound (infinite: none at all).
    Below(f32),
}

/// The most settled vertices kept in all (4 bytes each): past it the kept searches are
/// dropped and keeping starts over, so that memory stays bounded on large meshes.
const MAX_KEPT_VERTICES: usize = 1 << 25;

/// A search's bound as the search compares with it.
fn threshold(bound: f64) -> f32 {
    if bound.is_finite() {
        bound as f32
    } else {
        f32::INFINITY
    }
}

impl SearchCache {
    /// An empty cache for searches on `mesh` whose graph has radius `radius` (its k).
    pub fn new(mesh: &TriMesh, radius: u32) -> SearchCache {
        SearchCache {
            radius,
            n_vertices: mesh.n_vertices(),
            ids: HashMap::new(),
            near: Vec::new(),
            entries: HashMap::new(),
            floors: HashMap::new(),
            kept: 0,
        }
    }

    /// The number of `lp` as an obstacle, numbering it if it is new.
    pub fn loop_id(&mut self, mesh: &TriMesh, lp: &Loop) -> u32 {
        self.curve_id(mesh, &lp.vertices, &lp.sheets)
    }

    /// The number of dual path `path` as an obstacle, numbering it if it is new. Paths
    /// are obstacles like loops (added ones only refuse moves), numbered alike: a path
    /// never has a loop's vertex sequence (its ends are on the boundary).
    pub fn path_id(&mut self, mesh: &TriMesh, path: &BoundaryPath) -> u32 {
        self.curve_id(mesh, &path.vertices, &path.sheets)
    }

    /// The number of the curve with `vertices` on `sheets`, numbering it if it is new.
    fn curve_id(&mut self, mesh: &TriMesh, vertices: &[u32], sheets: &[u8]) -> u32 {
        let key: Vec<(u32, u8)> = vertices
            .iter()
            .copied()
            .zip(sheets.iter().copied())
            .collect();
        if let Some(&id) = self.ids.get(&key) {
            return id;
        }
        let id = self.near.len() as u32;
        self.near.push(self.within_radius(mesh, vertices));
        self.ids.insert(key, id);
        id
    }

    /// The sorted numbers of `loops` as obstacles.
    pub fn obstacle_ids(&mut self, mesh: &TriMesh, loops: &[Loop]) -> Vec<u32> {
        self.curve_obstacle_ids(mesh, loops, &[])
    }

    /// The sorted numbers of `loops` and `paths` as obstacles.
    pub fn curve_obstacle_ids(
        &mut self,
        mesh: &TriMesh,
        loops: &[Loop],
        paths: &[BoundaryPath],
    ) -> Vec<u32> {
        let mut ids: Vec<u32> = loops.iter().map(|l| self.loop_id(mesh, l)).collect();
        ids.extend(paths.iter().map(|p| self.path_id(mesh, p)));
        ids.sort_unstable();
        ids
    }

    /// The vertices within the radius of `vertices` (as [`Obstacles`] marks them near).
    fn within_radius(&self, mesh: &TriMesh, vertices: &[u32]) -> Vec<u64> {
        let mut set = vec![0u64; self.n_vertices.div_ceil(64)];
        let mut frontier: Vec<u32> = Vec::new();
        let mark = |set: &mut Vec<u64>, v: u32| {
            let (w, b) = (v as usize / 64, v % 64);
            let new = set[w] & (1 << b) == 0;
            set[w] |= 1 << b;
            new
        };
        for &v in vertices {
            if mark(&mut set, v) {
                frontier.push(v);
            }
        }
        for _ in 0..self.radius {
            let mut next = Vec::new();
            for &v in &frontier {
                for w in mesh.one_ring(v) {
                    if mark(&mut set, w) {
                        next.push(w);
                    }
                }
            }
            frontier = next;
        }
        set
    }

    /// What is known of the search from (`vertex`, `sheet`) with `bound`, avoiding the
    /// obstacle loops numbered `obstacles` (sorted): its answer when a kept search is
    /// known to run as a new one would, else its floor. `current` must be those
    /// obstacles; with untracked passes (which depend on the order loops were added
    /// in) nothing is known.
    pub fn lookup(
        &mut self,
        current: &Obstacles,
        obstacles: &[u32],
        vertex: u32,
        sheet: u8,
        bound: f64,
    ) -> Known {
        if current.untracked_passes() > 0 {
            return Known::Floor(f32::NEG_INFINITY);
        }
        let start = 4 * vertex + u32::from(sheet);
        match self.answer(obstacles, start, bound) {
            Some(answer) => Known::Answer(answer),
            None => Known::Floor(
                self.floors
                    .get(&start)
                    .copied()
                    .unwrap_or(f32::NEG_INFINITY),
            ),
        }
    }

    /// The kept answer for lifted start `start`, if still valid (see [`SearchCache::lookup`]).
    fn answer(&mut self, obstacles: &[u32], start: u32, bound: f64) -> Option<Option<Loop>> {
        let entry = self.entries.get_mut(&start)?;
        let limit = threshold(bound);
        let answer = match &entry.outcome {
            Outcome::Found(lp, cost) => Some((*cost < limit).then(|| lp.clone())),
            Outcome::Below(b) if limit <= *b => Some(None),
            Outcome::Below(_) => None,
        };
        let answer = answer?;
        if entry.obstacles != obstacles {
            // A loop taken out may open a way back to the start from a node the search
            // reached but skipped as on no cycle through it ([`super::ReturnClasses`]),
            // however far from what it settled: only added loops keep a search valid.
            // (Added loops only refuse moves, so a node that could not lead back still
            // cannot, and the cheaper loops still have every move they had.)
            if entry
                .obstacles
                .iter()
                .any(|id| obstacles.binary_search(id).is_err())
            {
                return None;
            }
            let near = &self.near;
            let mut added = obstacles
                .iter()
                .filter(|id| entry.obstacles.binary_search(id).is_err());
            let touched = added.any(|&id| {
                let set = &near[id as usize];
                entry
                    .settled
                    .iter()
                    .any(|&v| set[v as usize / 64] & (1 << (v % 64)) != 0)
            });
            if touched {
                return None;
            }
            // Still valid: the next check against these obstacles is free.
            entry.obstacles = obstacles.to_vec();
        }
        Some(answer)
    }

    /// Keeps a search from (`vertex`, `sheet`) with `bound` that avoided the obstacle
    /// loops `obstacles` (sorted), settled `settled` (sorted) and found `found` (with
    /// the cost it summed).
    pub fn store(
        &mut self,
        obstacles: &[u32],
        vertex: u32,
        sheet: u8,
        bound: f64,
        found: Option<(&Loop, f32)>,
        settled: Vec<u32>,
    ) {
        let outcome = match found {
            Some((lp, cost)) => Outcome::Found(lp.clone(), cost),
            None => Outcome::Below(threshold(bound)),
        };
        let start = 4 * vertex + u32::from(sheet);
        if obstacles.is_empty() {
            let floor = match &outcome {
                Outcome::Found(_, cost) => *cost,
                Outcome::Below(b) => *b,
            };
            let kept = self.floors.entry(start).or_insert(floor);
            *kept = kept.max(floor);
        }
        if self.kept + settled.len() > MAX_KEPT_VERTICES {
            self.entries.clear();
            self.kept = 0;
        }
        self.kept += settled.len();
        let old = self.entries.insert(
            start,
            Entry {
                obstacles: obstacles.to_vec(),
                outcome,
                settled: settled.into_boxed_slice(),
            },
        );
        self.kept -= old.map_or(0, |e| e.settled.len());
    }
}
