//! Splitting work over a board: one frame in stripes or column bands, or whole frames a part each ([`SplitKind`]), each part's view and output ([`parts`]), and the parts' images.

use super::configure::{ring_capacity, configure};
use super::{invalid, SLOWEST_CAMERA_FPS};
use crate::error::ScenarioError;
use crate::gray::Gray;
use crate::reference::Cost;
use s40_mapping::{LoadedRun, Placement, ProgramSource, Relative};
use serde::Deserialize;
use std::path::Path;

/// How a board splits the frame over its chips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SplitKind {
    /// Horizontal stripes of one frame, a part each.
    Stripes,
    /// Column bands of one frame, a part each (frames wider than a chip holds).
    Bands,
    /// Whole frames, a part each (frame-parallel): the parts take successive
    /// frames of a stream, so the board gives as many frames as it has parts
    /// in the time one part takes one, each frame as late as on one part.
    Frames,
}

/// A rectangle of the frame: columns `x0..x1`, rows `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Rect {
    /// First column.
    pub x0: usize,
    /// Past the last column.
    pub x1: usize,
    /// First row.
    pub y0: usize,
    /// Past the last row.
    pub y1: usize,
}

impl Rect {
    fn width(&self) -> usize {
        self.x1 - self.x0
    }

    fn height(&self) -> usize {
        self.y1 - self.y0
    }
}

/// One part of a split frame: a chip, or a placement's own board of chips.
#[derive(Debug)]
pub struct Part {
    /// Its first chip's name, which prefixes its roles and devices.
    pub chip: String,
    /// The chips it takes (one, or as many as its placement's own board has).
    pub chips: Vec<String>,
    /// What the chip reads: its view of the frame.
    pub view: Rect,
    /// The depth pixels it gives the frame.
    pub out: Rect,
    /// The view's left and right images.
    pub left: Gray,
    /// See `left`.
    pub right: Gray,
    /// The part alone (on one chip, or its placement's own board): the same
    /// programs and view, for comparing a board's simulation with its
    /// parts' one by one.
    pub alone: LoadedRun,
}

/// The fewest bands whose views, overlapping by `disparities + 1` columns,
/// hold `width` columns with `ring` columns a band; `None` when no number
/// does (a ring no wider than the overlap).
fn bands_needed(width: usize, ring: usize, disparities: usize) -> Option<usize> {
    let overlap = disparities + 1;
    let gain = ring.checked_sub(overlap).filter(|&g| g > 0)?;
    Some(width.saturating_sub(overlap).div_ceil(gain).max(1))
}


/// The parts of a `width` x `height` frame split `kind` over `chips` chips
/// (module docs, "Boards") for `disparities` disparities; `Err` says why it
/// cannot be split so, `ring` being the most columns a chip's row ring holds.
pub fn parts(kind: SplitKind, (width, height): (usize, usize), chips: usize, disparities: usize, ring: usize) -> Result<Vec<Rect>, String> {
    let outs = outputs(kind, (width, height), chips, disparities);
    match kind {
        SplitKind::Stripes => {
            if height < 3 * chips {
                return Err(format!("{height} rows cannot be cut into {chips} stripes of at least 3 rows"));
            }
            Ok(outs.iter().map(|o| Rect { y0: o.y0.saturating_sub(2), y1: (o.y1 + 2).min(height), ..*o }).collect())
        }
        SplitKind::Bands => {
            let most = (chips * ring).saturating_sub((chips - 1) * (disparities + 1));
            if width > most {
                return Err(format!(
                    "{width} columns do not fit {chips} bands: a chip's row ring holds {ring}, with {} columns of overlap between bands the board holds at most {most}{}",
                    disparities + 1,
                    bands_needed(width, ring, disparities).map(|k| format!("; {k} bands would hold it, on a board of {k} times the placement's chips")).unwrap_or_default()
                ));
            }
            if outs.iter().any(|o| o.x1 <= o.x0) {
                return Err(format!("{width} columns are too few for {chips} bands of {disparities} disparities: a band would give no column"));
            }
            let views: Vec<Rect> = outs
                .iter()
                .map(|o| Rect { x0: if o.x0 == 0 { 0 } else { o.x0 - disparities }, x1: if o.x1 == width { width } else { o.x1 + 1 }, ..*o })
                .collect();
            if views.iter().any(|v| v.width() > ring) {
                return Err(format!(
                    "{width} columns do not fit {chips} bands: a chip's row ring holds {ring}, with {} columns of overlap between bands the board holds at most {most}",
                    disparities + 1
                ));
            }
            if views.iter().any(|v| v.width() < disparities + 2) {
                return Err(format!("{width} columns cut into {chips} bands leave a band narrower than the {} columns {disparities} disparities need", disparities + 2));
            }
            Ok(views)
        }
        SplitKind::Frames if width > ring => Err(format!("a whole frame of {width} columns does not fit a chip's row ring of {ring}: split it in column bands (\"bands\")")),
        SplitKind::Frames => Ok(outs),
    }
}

/// The depth pixels each chip gives the frame: stripes of equal height;
/// bands whose views (with their overlap) are of equal width, so that a
/// board holds the widest frame its row rings can; the whole frame (of its
/// own time) for frames.
pub(super) fn outputs(kind: SplitKind, (width, height): (usize, usize), chips: usize, disparities: usize) -> Vec<Rect> {
    let share = |total: usize, k: usize| (k * total / chips, (k + 1) * total / chips);
    match kind {
        SplitKind::Stripes => (0..chips)
            .map(|k| {
                let (a, b) = share(height, k);
                Rect { x0: 0, x1: width, y0: a, y1: b }
            })
            .collect(),
        SplitKind::Bands => {
            // Band k's view starts D columns before its first output column
            // (band 0's at 0) and ends one past its last (the last band's at
            // W); views of equal width cover W + (chips - 1)(D + 1) columns.
            let total = width + (chips - 1) * (disparities + 1);
            let mut start = 0;
            let mut out = vec![];
            for k in 0..chips {
                let (a, b) = share(total, k);
                let view_start = if k == 0 { 0 } else { start - disparities.min(start) };
                let end = if k + 1 == chips { width } else { (view_start + (b - a)).saturating_sub(1).clamp(start, width) };
                out.push(Rect { x0: start, x1: end, y0: 0, y1: height });
                start = end;
            }
            out
        }
        SplitKind::Frames => vec![Rect { x0: 0, x1: width, y0: 0, y1: height }; chips],
    }
}

fn crop(img: &Gray, r: Rect) -> Gray {
    let mut g = Gray::new(r.width(), r.height());
    for y in 0..r.height() {
        for x in 0..r.width() {
            g.pixels[y * r.width() + x] = img.at(r.x0 + x, r.y0 + y);
        }
    }
    g
}

/// A frame to split: the placement each part copies and what configures it.
pub(super) struct Frame<'a> {
    /// The placement's file, relative to the scenario.
    pub(super) placement_file: &'a str,
    /// The placement, its keys set.
    pub(super) placement: &'a Placement,
    /// The cost the PEs compute.
    pub(super) cost: Cost,
    /// The cameras' frame rate, if limited.
    pub(super) camera_fps: Option<f64>,
    /// The PE chain's length.
    pub(super) disparities: usize,
    /// The whole frame's left view.
    pub(super) left: &'a Gray,
    /// The whole frame's right view.
    pub(super) right: &'a Gray,
}

/// A frame split over a board: the board's chip, each part, and the whole
/// frame on one placement when it fits (the speedup's baseline).
pub(super) struct Split {
    pub(super) run: LoadedRun,
    pub(super) parts: Vec<Part>,
    pub(super) one_chip: Option<LoadedRun>,
}

/// Split `frame` over `board` (a file relative to the scenario `file`, in
/// folder `base`) the `kind` way: a copy of the placement a part, each with
/// its view, merged onto the board.
pub(super) fn over_board(file: &str, (board, kind): (&str, SplitKind), frame: &Frame<'_>, base: &Path, files: &dyn ProgramSource) -> Result<Split, ScenarioError> {
    let Frame { placement_file, placement, cost, camera_fps, disparities, left, right } = *frame;
    let placement_files = Relative::to(files, placement_file);
    let btext = files.read(board).map_err(|e| invalid(file, "board", format!("cannot read {board}: {e}")))?;
    let spec = s40_mapping::BoardSpec::parse(board, &btext, &Relative::to(files, board))?;
    let chips = spec.board.chips.clone();
    // A placement on a board of its own takes that many chips a part.
    let own_board = match placement.board_file() {
        Some(b) => {
            let text = placement_files.read(b).map_err(|e| invalid(placement_file, "board", format!("cannot read {b}: {e}")))?;
            Some(s40_mapping::BoardSpec::parse(b, &text, &Relative::to(&placement_files, b))?)
        }
        None => None,
    };
    let own: Vec<String> = own_board.as_ref().map(|b| b.board.chips.clone()).unwrap_or_default();
    let per_part = own.len().max(1);
    if chips.len() % per_part != 0 {
        return Err(invalid(
            file,
            "board",
            format!("{board} has {} chips, but each part of the split takes the {per_part} of {placement_file}: the board needs a multiple of {per_part}", chips.len()),
        ));
    }
    let n = chips.len() / per_part;
    if let Some(ob) = &own_board {
        joined_as_own(file, (board, &spec), ob, n)?;
    }
    let ring = ring_capacity(placement);
    let outs = outputs(kind, (left.width, left.height), n, disparities);
    let views = parts(kind, (left.width, left.height), n, disparities, ring)
        .map_err(|m| invalid(file, "input", format!("{}x{} on {board} ({n} parts of {per_part} chip(s)): {m}", left.width, left.height)))?;
    // Parts that take turns at a stream's frames each see every n-th frame:
    // the model deals each part its frame at the stream's rate over n.
    let part_fps = camera_fps.map(|fps| if kind == SplitKind::Frames { fps / n as f64 } else { fps });
    if let Some(f) = part_fps.filter(|&f| f < SLOWEST_CAMERA_FPS) {
        return Err(invalid(file, "camera-fps", format!("{}: each of the {n} parts' cameras delivers every {n}th frame, at {f} frames a second, and a frame must arrive within the 281 s a run can simulate", camera_fps.unwrap_or_default())));
    }
    let mut parts = vec![];
    let mut copies = vec![];
    for (k, (group, view)) in chips.chunks(per_part).zip(views).enumerate() {
        let (l, r) = (crop(left, view), crop(right, view));
        let mut p = placement.clone();
        configure(placement_file, &mut p, cost, (&l, &r), part_fps, None)?;
        let alone = p.load(placement_file, &placement_files)?;
        let prefix = group[0].clone();
        copies.push(s40_mapping::BoardPart { prefix: prefix.clone(), chips: group.to_vec(), own: own.clone(), placement: p });
        parts.push(Part { chip: prefix, chips: group.to_vec(), view, out: outs[k], left: l, right: r, alone });
    }
    let board_rel = relative_to(base, board, placement_file);
    let merged = Placement::on_board(placement_file, &board_rel, copies)?;
    let one_chip = match left.width <= ring {
        true => {
            let mut p = placement.clone();
            configure(placement_file, &mut p, cost, (left, right), camera_fps, None)?;
            Some(p.load(placement_file, &placement_files)?)
        }
        false => None,
    };
    Ok(Split { run: merged.load(placement_file, &placement_files)?, parts, one_chip })
}

/// Each of the `n` parts' chips of `board` must be joined as the
/// placement's own board `own` joins its.
fn joined_as_own(file: &str, (board, spec): (&str, &s40_mapping::BoardSpec), own: &s40_mapping::BoardSpec, n: usize) -> Result<(), ScenarioError> {
    let big = &spec.board;
    let per_part = own.board.chips.len();
    for k in 0..n {
        for (x, y) in own.board.links() {
            let at = |e: s40_engine::CoreId| big.global(k * per_part + own.board.chip_of(e), own.board.local(e));
            let (bx, by) = (at(x), at(y));
            if !big.links().any(|l| l == (bx, by) || l == (by, bx)) {
                return Err(invalid(
                    file,
                    "board",
                    format!(
                        "{board} does not join {} and {} by SerDes, as {} joins {} and {}: part {} of the split takes chips {}",
                        big.name(bx),
                        big.name(by),
                        own.file,
                        own.board.name(x),
                        own.board.name(y),
                        k + 1,
                        big.chips[k * per_part..(k + 1) * per_part].join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// `path` (relative to the scenario's folder `base`) as a path relative to
/// the folder of `placement` (also relative to `base`, or absolute).
fn relative_to(base: &Path, path: &str, placement: &str) -> String {
    let target = base.join(path);
    let from = base.join(placement);
    let dir = from.parent().unwrap_or(base);
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    pathdiff::diff_paths(abs(&target), abs(dir)).unwrap_or_else(|| abs(&target)).display().to_string()
}

#[cfg(test)]
mod bands_tests {
    /// The fewest bands is the first count `parts` takes.
    #[test]
    fn bands_needed_is_the_first_count_that_fits() {
        for (width, ring, d) in [(1000, 385, 16), (753, 385, 16), (754, 385, 16), (385, 385, 16), (2000, 385, 63), (720, 385, 64)] {
            let k = super::bands_needed(width, ring, d).unwrap();
            assert!(super::parts(super::SplitKind::Bands, (width, 8), k, d, ring).is_ok(), "{width} {k}");
            assert!(k == 1 || super::parts(super::SplitKind::Bands, (width, 8), k - 1, d, ring).is_err(), "{width} {k}");
        }
    }
}
