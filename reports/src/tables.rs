//! The CSV files of a report folder, for spreadsheets and scripts:
//! `cores.csv` (one row a core), `links.csv` (one row a link between roles:
//! words, utilisation, time each end spent blocked on it) and `roles.csv`
//! (one row a role group). Numbers are plain numbers, units in the column
//! names (times in ns, to the picosecond). Every table has the same shape
//! on a chip and on a board: a core is a `chip` name (empty on a lone chip)
//! and a `core` number on that chip.

use crate::run_summary::TableRole;
use crate::summary::role_groups;
use s40_engine::{Board, ChipReport, CoreId};

/// A link between roles, as the mapper routed it.
#[derive(Clone, Debug)]
pub struct LinkRow {
    /// "a.out -> b.in".
    pub name: String,
    /// The writer, or for an undirected link the first role by name.
    pub writer: String,
    /// The reader, or the other role.
    pub reader: String,
    /// The cores it passes, writer first.
    pub path: Vec<CoreId>,
}

fn write(head: &[&str], rows: Vec<Vec<String>>) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(vec![]);
    w.write_record(head).map_err(|e| e.to_string())?;
    for r in rows {
        w.write_record(&r).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

/// Picoseconds as nanoseconds, to the picosecond.
fn ns(ps: u64) -> String {
    format!("{}.{:03}", ps / 1000, ps % 1000)
}

/// A core's chip name and its number on that chip.
fn chip_core(grid: &Board, id: CoreId) -> [String; 2] {
    [grid.chips[grid.chip_of(id)].clone(), grid.local(id).0.to_string()]
}

/// `cores.csv`: every core, programmed or not, by chip and core number.
pub fn cores(r: &ChipReport, roles: &[TableRole], grid: &Board) -> Result<Vec<u8>, String> {
    let secs = r.seconds.max(1e-18);
    let rows = r
        .cores
        .iter()
        .map(|c| {
            let role = roles.iter().find(|x| x.core == c.id.0);
            let (words_in, words_out) = c.words_by_port.values().fold((0, 0), |(a, b), w| (a + w.words_in, b + w.words_out));
            let [chip, core] = chip_core(grid, c.id);
            vec![
                chip,
                core,
                c.x.to_string(),
                c.y.to_string(),
                role.map(|x| x.role.clone()).unwrap_or_default(),
                role.map(|x| x.program.clone()).unwrap_or_default(),
                role.map(|x| x.words.to_string()).unwrap_or_default(),
                role.is_some_and(|x| x.relay).to_string(),
                c.ops.to_string(),
                ns(c.active_ps),
                ns(c.suspended_ps),
                ns(c.idle_ps),
                format!("{:.4}", c.activity * 100.0),
                words_in.to_string(),
                words_out.to_string(),
                format!("{:.6e}", c.energy_j),
                format!("{:.6}", c.energy_j / secs * 1e3),
            ]
        })
        .collect();
    let head = [
        "chip", "core", "x", "y", "role", "program", "program_words", "relay", "ops", "active_ns", "suspended_ns", "idle_ns", "active_pct", "words_in", "words_out",
        "energy_j", "power_mw",
    ];
    write(&head, rows)
}

/// `links.csv`: per link, its ends `a` and `b` (writer and reader when
/// `directed`), the words it carried, the share of the run its slowest hop
/// was busy moving them (`words` × the transfer cost, a SerDes word's when
/// the path crosses a SerDes link, / the run), and how long each end waited
/// on it to read and to write, in ns. Each end's core is its chip and number.
pub fn links(r: &ChipReport, grid: &Board, (transfer_ps, serdes_ps): (u64, u64), links: &[LinkRow]) -> Result<Vec<u8>, String> {
    // The core at one end, the core next to it on the path, and its port's waits.
    let end = |core: CoreId, next: CoreId| -> (String, u64, u64, u64) {
        let Some(side) = grid.side_towards(core, next) else { return (String::new(), 0, 0, 0) };
        let c = &r.cores[core.0 as usize];
        let p = grid.port_of(core, side).name();
        let words = c.words_by_port.get(p).map_or(0, |x| x.words_in + x.words_out);
        let wait = c.wait_by_port.get(p).copied().unwrap_or_default();
        (side.name().to_string(), words, wait.read_ps, wait.write_ps)
    };
    let rows = links
        .iter()
        .filter(|l| l.path.len() >= 2)
        .map(|l| {
            let n = l.path.len();
            let (a, b) = (l.path[0], l.path[n - 1]);
            let (a_side, words, a_read, a_write) = end(a, l.path[1]);
            let (b_side, _, b_read, b_write) = end(b, l.path[n - 2]);
            // Every word crosses every hop: a path over SerDes is as busy as its SerDes hop.
            let serdes = l.path.windows(2).any(|h| grid.side_towards(h[0], h[1]).is_some_and(|s| grid.is_serdes(h[0], s)));
            let cost = if serdes { serdes_ps } else { transfer_ps };
            let busy = if r.end_ps == 0 { 0.0 } else { (words as f64 * cost as f64 / r.end_ps as f64 * 100.0).min(100.0) };
            let ([a_chip, a_core], [b_chip, b_core]) = (chip_core(grid, a), chip_core(grid, b));
            vec![
                l.name.clone(),
                l.name.contains("->").to_string(),
                l.writer.clone(),
                l.reader.clone(),
                a_chip,
                a_core,
                b_chip,
                b_core,
                a_side,
                b_side,
                (n - 1).to_string(),
                (n - 2).to_string(),
                words.to_string(),
                format!("{busy:.4}"),
                ns(a_read),
                ns(a_write),
                ns(b_read),
                ns(b_write),
            ]
        })
        .collect();
    let head = [
        "link", "directed", "a", "b", "a_chip", "a_core", "b_chip", "b_core", "a_side", "b_side", "hops", "relays", "words", "busy_pct", "a_read_blocked_ns",
        "a_write_blocked_ns", "b_read_blocked_ns", "b_write_blocked_ns",
    ];
    write(&head, rows)
}

/// `roles.csv`: per role group (`pe` for `pe0`..`pe15`, `relay` for
/// relays); on a board, per chip, then pooled over the board with `chip`
/// `(all)`. Energy shares are of the whole chip or board.
pub fn roles(r: &ChipReport, roles: &[TableRole], grid: &Board) -> Result<Vec<u8>, String> {
    let total: f64 = r.cores.iter().map(|c| c.energy_j).sum::<f64>().max(1e-300);
    let secs = r.seconds.max(1e-18);
    let mut slices: Vec<(String, Option<usize>)> = vec![];
    if grid.is_board() {
        slices.extend(grid.chips.iter().enumerate().map(|(k, c)| (c.clone(), Some(k))));
    }
    slices.push((if grid.is_board() { "(all)".to_string() } else { String::new() }, None));
    let mut rows = vec![];
    for (chip, k) in slices {
        let on = roles.iter().filter(|x| k.is_none_or(|k| grid.chip_of(CoreId(x.core)) == k));
        for (name, (n, ops, act, e)) in role_groups(r, on.map(|x| (x.core, x.role.as_str()))) {
            rows.push(vec![
                chip.clone(),
                name,
                n.to_string(),
                ops.to_string(),
                format!("{:.4}", act / n as f64 * 100.0),
                format!("{:.6}", e / secs * 1e3),
                format!("{:.4}", e / total * 100.0),
            ]);
        }
    }
    write(&["chip", "role", "cores", "ops", "mean_active_pct", "power_mw", "energy_share_pct"], rows)
}

/// One latency distribution of a run: what it is, the link's ends (empty
/// for a pixel distribution), the distribution.
#[derive(Clone, Copy, Debug)]
pub struct LatencyRow<'a> {
    /// `pixel` (camera to depth map) or `link`.
    pub what: &'a str,
    /// The link's writer, "core role" or "device NAME".
    pub writer: &'a str,
    /// Its reader.
    pub reader: &'a str,
    /// The distribution, steps.
    pub dist: &'a crate::noc::Distribution,
}

/// `latency.csv`: a row a distribution, its count, mean and percentiles in steps.
pub fn latency(rows: &[LatencyRow<'_>]) -> Result<Vec<u8>, String> {
    let head = ["what", "writer", "reader", "count", "mean_steps", "min_steps", "p50_steps", "p90_steps", "p99_steps", "max_steps"];
    let body = rows
        .iter()
        .map(|r| {
            let d = r.dist;
            let mut c = vec![r.what.to_string(), r.writer.to_string(), r.reader.to_string(), d.count.to_string(), format!("{:.3}", d.mean)];
            c.extend([d.min, d.p50, d.p90, d.p99, d.max].map(|v| v.to_string()));
            c
        })
        .collect();
    write(&head, body)
}

/// `latency-histogram.csv`: every distribution's bins, a row a bin.
pub fn latency_histogram(rows: &[LatencyRow<'_>]) -> Result<Vec<u8>, String> {
    let head = ["what", "writer", "reader", "from_steps", "to_steps", "count"];
    let body = rows
        .iter()
        .flat_map(|r| r.dist.histogram.iter().map(move |&(a, b, n)| vec![r.what.to_string(), r.writer.to_string(), r.reader.to_string(), a.to_string(), b.to_string(), n.to_string()]))
        .collect();
    write(&head, body)
}

/// `series-cores.csv`: each core's activity in each window after the
/// warm-up (`end`: the run's end, ps).
pub fn series_cores(s: &crate::noc::Series, (end, step_ps): (u64, u64), roles: &[TableRole], grid: &Board) -> Result<Vec<u8>, String> {
    let head = ["window", "from_step", "to_step", "chip", "core", "role", "activity_pct"];
    // Each core's chip, number and role, once.
    let labels: Vec<[String; 3]> = grid
        .ids()
        .map(|c| {
            let [chip, core] = chip_core(grid, c);
            [chip, core, roles.iter().find(|r| r.core == c.0).map(|r| r.role.clone()).unwrap_or_default()]
        })
        .collect();
    let mut body = vec![];
    for k in s.first..s.windows {
        let (a, b) = (k as u64 * s.window_ps, ((k as u64 + 1) * s.window_ps).min(end));
        for (c, label) in labels.iter().enumerate() {
            let pct = s.activity(c, k, end) * 100.0;
            let mut row = vec![k.to_string(), (a / step_ps.max(1)).to_string(), b.div_ceil(step_ps.max(1)).to_string()];
            row.extend(label.iter().cloned());
            row.push(format!("{pct:.3}"));
            body.push(row);
        }
    }
    write(&head, body)
}

/// `series-links.csv`: each link's words in each window after the warm-up,
/// and as words a second; `name` names a link's ends.
pub fn series_links(s: &crate::noc::Series, (end, step_ps): (u64, u64), name: &dyn Fn(&crate::noc::LinkEnds) -> (String, String)) -> Result<Vec<u8>, String> {
    let head = ["window", "from_step", "to_step", "writer", "reader", "words", "words_per_s"];
    let names: Vec<(&crate::noc::LinkEnds, (String, String))> = s.words.keys().map(|k| (k, name(k))).collect();
    let mut body = vec![];
    for k in s.first..s.windows {
        let (a, b) = (k as u64 * s.window_ps, ((k as u64 + 1) * s.window_ps).min(end));
        for (key, (w, r)) in &names {
            let words = s.words[*key].get(k).copied().unwrap_or(0);
            let per_s = words as f64 / (b.saturating_sub(a).max(1) as f64 * 1e-12);
            body.push(vec![k.to_string(), (a / step_ps.max(1)).to_string(), b.div_ceil(step_ps.max(1)).to_string(), w.clone(), r.clone(), words.to_string(), format!("{per_s:.0}")]);
        }
    }
    write(&head, body)
}
