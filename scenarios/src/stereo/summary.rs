//! What a stereo or obstacle-avoidance run prints: the frame, exactness, accuracy, the board's chips and links, the figures beside the paper's.

use super::figures::{accuracy, interior_vs_reference, pct, figure_rows, steering, oa_rows};
use super::split::SplitKind;
use super::{StereoResult, StereoScenario};
use crate::experiment::status;
use s40_reports::group;
use s40_reports::run_summary::Summary;

/// The summary: the frame, exactness, accuracy, and the figures beside the paper's.
pub fn summary(file: &str, s: &StereoScenario, r: &StereoResult) -> Summary {
    if s.oa.is_some() {
        return oa_summary(file, s, r);
    }
    let (w, h) = (s.left.width, s.left.height);
    let mut o = Summary::default();
    o.line("scenario", format!("{} ({file})", s.name));
    o.line("frame", format!("{w}x{h}, {} disparities, 3x3 window, {}, profile {}", s.disparities, s.cost.name(), r.report.profile));
    let frames = if r.frames > 1 { format!(" ({} frames)", r.frames) } else { String::new() };
    o.line("run", format!("{}; {} cores programmed, {} words moved{frames}", status(r.stop.as_ref()), s.run.roles.len(), group(r.report.transfers)));
    board_lines(&mut o, s, r);
    if r.stop.is_some() {
        o.line("exact", "not applicable: the frame did not finish");
    } else {
        o.line(
            "exact",
            format!(
                "{} of {} depth words equal the reference ({})",
                group(r.outputs.min(r.expected).saturating_sub(r.mismatches) as u64),
                group(r.expected as u64),
                if r.mismatches == 0 && r.outputs == r.expected { "bit-exact" } else { "MISMATCH" }
            ),
        );
        if let Some((differ, border, n)) = r.whole_frame {
            let line = match (differ, border) {
                (0, _) => format!("the stitched depth map equals the whole frame's reference in all {} pixels", group(n as u64)),
                (d, b) if d == b => format!(
                    "the stitched depth map differs from the whole frame's reference in {} of {} pixels, all in the border columns where the whole frame's stream wraps (x < {}, x = {})",
                    group(d as u64), group(n as u64), s.disparities, w - 1
                ),
                (d, b) => format!("the stitched depth map differs from the whole frame's reference in {} of {} pixels, {} of them off the border columns (MISMATCH)", group(d as u64), group(n as u64), group((d - b) as u64)),
            };
            o.line("whole", line);
        }
        if let Some((all, masked)) = accuracy(s, &r.depth) {
            let mut line = format!("bad pixels (|d - truth| > 1): {:.2}% of {} known", pct(all.0, all.1), group(all.1 as u64));
            if let Some(m) = masked {
                line += &format!(", {:.2}% of {} non-occluded", pct(m.0, m.1), group(m.1 as u64));
            }
            o.line("accuracy", line);
        }
        if let Some((all, masked)) = super::figures::accuracy_decidable(s, &r.depth) {
            let mut line = format!("where decidable (x >= {}, not the last column, first or last row): {:.2}% of {} known", s.disparities, pct(all.0, all.1), group(all.1 as u64));
            if let Some(m) = masked {
                line += &format!(", {:.2}% of {} non-occluded", pct(m.0, m.1), group(m.1 as u64));
            }
            o.line("", line);
        }
        if let Some((d, n)) = interior_vs_reference(s, &r.depth) {
            o.line("interior", format!("{} of {} pixels differ from the shared reference map", group(d as u64), group(n as u64)));
        }
    }
    o.figures = figure_rows(s, r);
    o.blocks.push("\nMOPs here count executed opcodes; the paper's come from an operation count of the algorithm.\n".into());
    o
}

/// A board's lines: how the frame is split, each chip's figures, the SerDes links.
fn board_lines(o: &mut Summary, s: &StereoScenario, r: &StereoResult) {
    if r.chips.len() < 2 {
        return;
    }
    let board = s.run.builder.board_shape();
    let per_part = s.parts.first().map_or(1, |p| p.chips.len());
    let each = if per_part == 1 { "a chip each".to_string() } else { format!("{per_part} chips each, the PE chain over them") };
    let how = match s.split {
        Some(SplitKind::Stripes) => format!("{} horizontal stripes, {each}", s.parts.len()),
        Some(SplitKind::Bands) => format!("{} column bands, {each}", s.parts.len()),
        Some(SplitKind::Frames) => format!("{} whole frames at once, {each} (the scenario's pair on each)", s.parts.len()),
        None => format!("the PE chain over {} chips", board.chips.len()),
    };
    o.line("board", format!("{} chips ({}), {how}", board.chips.len(), board.chips.join(", ")));
    for (k, c) in r.chips.iter().enumerate() {
        // A part's view, on its first chip's line.
        let first = k % per_part == 0;
        let part = match (s.parts.get(k / per_part).filter(|_| first), r.part_done_ps.get(k / per_part)) {
            (Some(p), Some(done)) => {
                let view = match s.split {
                    Some(SplitKind::Frames) => format!("frame {} of {}", k / per_part + 1, s.parts.len()),
                    _ => format!("view {}x{} at ({},{})", p.view.x1 - p.view.x0, p.view.y1 - p.view.y0, p.view.x0, p.view.y0),
                };
                format!(", {view}, its last depth word at step {}", group(done / r.report.step_ps.max(1)))
            }
            _ => String::new(),
        };
        let busy = c.cores.iter().filter(|x| x.role.is_some()).count();
        o.line(
            &format!("chip {}", c.chip.clone().unwrap_or_default()),
            format!(
                "{} cores programmed, {:.1} mW ({:.1}% of max), {:.3} mJ a frame{part}",
                busy,
                c.power_mw,
                c.power_pct_of_max,
                c.energy_j * 1e3,
            ),
        );
    }
    let step = r.report.step_ps.max(1);
    for (a, b) in board.links() {
        let words: u64 = [a, b]
            .iter()
            .map(|&end| {
                let port = board.port_of(end, board.serdes_side(end)).name().to_string();
                r.report.cores[end.0 as usize].words_by_port.get(&port).map_or(0, |w| w.words_out)
            })
            .sum();
        let busy_ps = words * s.run.builder.profile().serdes_word().0;
        if words == 0 {
            o.line("SerDes", format!("{} - {}: unused", board.name(a), board.name(b)));
            continue;
        }
        o.line(
            "SerDes",
            format!(
                "{} - {}: {} words, {} steps on the wire ({:.1}% of the frame)",
                board.name(a),
                board.name(b),
                group(words),
                group(busy_ps / step),
                if r.report.end_ps > 0 { busy_ps as f64 * 100.0 / r.report.end_ps as f64 } else { 0.0 }
            ),
        );
    }
}

fn oa_summary(file: &str, s: &StereoScenario, r: &StereoResult) -> Summary {
    let (w, h) = (s.left.width, s.left.height);
    let oa = s.oa.unwrap_or_default();
    let mut o = Summary::default();
    o.line("scenario", format!("{} ({file})", s.name));
    o.line(
        "frame",
        format!(
            "{w}x{h}, {} depth, obstacle avoidance: 12 stripes, white = disparity >= {}, {}",
            s.cost.name(),
            oa.near,
            if oa.tiles { "4x12 tiles" } else { "winner only" }
        ),
    );
    o.line("run", format!("{}; {} cores programmed", status(r.stop.as_ref()), s.run.roles.len()));
    let values = r.oa_values.clone().unwrap_or_default();
    let want = if oa.tiles { 49 } else { 1 };
    if r.stop.is_some() {
        o.line("exact", "not applicable: the run did not finish");
    } else {
        o.line(
            "exact",
            format!(
                "{} of {want} UART values equal the reference ({})",
                values.len() - r.mismatches.min(values.len()),
                if r.mismatches == 0 && values.len() == want { "bit-exact" } else { "MISMATCH" }
            ),
        );
    }
    if oa.tiles && values.len() == 49 {
        o.line("tiles", "white pixels per tile, top band first:");
        for band in values[..48].chunks(12) {
            o.line("", band.iter().map(|v| format!("{v:>5}")).collect::<String>());
        }
    }
    if let Some(st) = steering(s, &values) {
        o.line("steer", format!("winner stripe {} of 12: heading {:+.3} of the field of view ({:+.1}/12)", st.stripe + 1, st.heading, st.heading * 12.0));
        if let Some((k, hd)) = st.lower {
            o.line("host", format!("ignoring the top band: stripe {} of 12, heading {:+.3} ({:+.1}/12)", k + 1, hd, hd * 12.0));
        }
    }
    o.figures = oa_rows(s, r);
    o
}
