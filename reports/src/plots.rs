//! Plots beside the heatmap: activity over time by role group
//! (`utilisation`), power by role group and by core (`power`), and where
//! each core waits (`ports`: suspended time by port and direction).
//!
//! Activity over time comes from the event stream through [`Utilisation`],
//! an observer that bins each core's suspended intervals; the bins double in
//! width whenever the run outgrows them, so memory stays bounded.

use crate::summary::{group_of, CoreRole};
use plotters::coord::ranged1d::SegmentedCoord;
use plotters::coord::types::RangedCoordusize;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use s40_engine::{ChipReport, CoreId, Board, Endpoint, Observer, Picos, Side, SimEvent};
use std::collections::BTreeMap;

const BINS: usize = 400;

/// Bins each core's suspended time as the run goes.
#[derive(Debug, Clone)]
pub struct Utilisation {
    /// The bin width asked for; bins double in width as the run goes on.
    start_width: u64,
    width: u64,
    /// Suspended picoseconds per core per bin.
    suspended: Vec<Vec<u64>>,
    since: Vec<Option<u64>>,
}

impl Utilisation {
    /// An empty record for `cores` cores, starting with bins of `width` ps.
    pub fn new(cores: usize, width: Picos) -> Utilisation {
        Utilisation { start_width: width.0.max(1), width: width.0.max(1), suspended: vec![vec![0; BINS]; cores], since: vec![None; cores] }
    }

    fn add(&mut self, core: usize, mut a: u64, b: u64) {
        while b > self.width * BINS as u64 {
            for bins in &mut self.suspended {
                for i in 0..BINS / 2 {
                    bins[i] = bins[2 * i] + bins[2 * i + 1];
                }
                bins[BINS / 2..].iter_mut().for_each(|x| *x = 0);
            }
            self.width *= 2;
        }
        while a < b {
            let bin = (a / self.width) as usize;
            let end = ((bin as u64 + 1) * self.width).min(b);
            self.suspended[core][bin.min(BINS - 1)] += end - a;
            a = end;
        }
    }

    /// Close every open suspension at `end`; returns (bin width in ps, number
    /// of bins used, activity per core per bin in 0..1).
    pub fn finish(mut self, end: Picos) -> (u64, usize, Vec<Vec<f64>>) {
        for c in 0..self.since.len() {
            if let Some(s) = self.since[c].take() {
                self.add(c, s, end.0.max(s));
            }
        }
        self.add(0, end.0, end.0);
        let used = (end.0.div_ceil(self.width) as usize).clamp(1, BINS);
        let w = self.width;
        let act = self
            .suspended
            .iter()
            .map(|bins| {
                (0..used)
                    .map(|i| {
                        let span = (end.0.min((i as u64 + 1) * w)).saturating_sub(i as u64 * w).max(1);
                        1.0 - (bins[i] as f64 / span as f64).min(1.0)
                    })
                    .collect()
            })
            .collect();
        (w, used, act)
    }
}

/// Bins add up and merge pairwise, so the result does not depend on the
/// order cores come in; each core's own events come in its time order from
/// either engine.
impl Observer for Utilisation {
    fn any_order(&self) -> bool {
        true
    }

    fn restart(&mut self) {
        *self = Utilisation::new(self.since.len(), Picos(self.start_width));
    }

    fn on_event(&mut self, event: &SimEvent) {
        match *event {
            SimEvent::Suspend { time, core, .. } => {
                if let Some(s) = self.since.get_mut(core.0 as usize) {
                    *s = Some(time.0);
                }
            }
            SimEvent::Transfer { start, from, to, .. } => {
                for e in [from, to] {
                    if let Endpoint::Core(c, _) = e {
                        let c = c.0 as usize;
                        if let Some(s) = self.since.get_mut(c).and_then(Option::take) {
                            self.add(c, s, start.0.max(s));
                        }
                    }
                }
            }
        }
    }
}

/// The colours of role groups (in name order, as charts list them): the
/// stereo roles always have their own; any other takes one from its name,
/// moved on to the next colour free among the groups of this run, so no two
/// groups of a chart share one while the same roles keep theirs run to run.
pub fn role_colours(groups: &[String]) -> Vec<RGBColor> {
    const KNOWN: [&str; 10] = ["pe", "lring", "rring", "lin", "rin", "min", "dout", "relay", "white", "obavoid"];
    const FIXED: [usize; 10] = [3, 2, 6, 1, 5, 4, 0, 7, 9, 8];
    let known = |g: &str| KNOWN.iter().position(|k| *k == g).map(|i| FIXED[i]);
    let mut used: Vec<usize> = groups.iter().filter_map(|g| known(g)).collect();
    groups
        .iter()
        .map(|g| {
            let i = known(g).unwrap_or_else(|| {
                let mut i = g.bytes().fold(7usize, |h, b| h.wrapping_mul(31).wrapping_add(b as usize)) % PALETTE;
                for _ in 0..PALETTE {
                    if !used.contains(&i) {
                        break;
                    }
                    i = (i + 1) % PALETTE;
                }
                used.push(i);
                i
            });
            colour(i)
        })
        .collect()
}

/// Colours in the palette.
const PALETTE: usize = 10;

fn colour(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [(230, 80, 60), (70, 140, 230), (90, 190, 90), (240, 180, 40), (170, 90, 200), (60, 190, 190), (240, 120, 180), (140, 140, 140), (180, 120, 60), (120, 200, 240)];
    let (r, g, b) = P[i % P.len()];
    RGBColor(r, g, b)
}

/// An axis of `n` equal slots, labelled at their centres. plotters' integer
/// ranges include their end, so the axis is over `0..n - 1`: `0..n` would add
/// an empty slot at the end.
fn slots(n: usize) -> SegmentedCoord<RangedCoordusize> {
    (0..n.max(1) - 1).into_segmented()
}

/// The left and right edges of slot `k` of `n` (the last ends at the axis end).
fn slot(k: usize, n: usize) -> (SegmentValue<usize>, SegmentValue<usize>) {
    (SegmentValue::Exact(k), if k + 1 >= n { SegmentValue::Last } else { SegmentValue::Exact(k + 1) })
}

/// A slot's label at its centre, none at the edges.
fn centre_label<T: ToString>(v: &SegmentValue<usize>, label: impl Fn(usize) -> T) -> String {
    match v {
        SegmentValue::CenterOf(k) => label(*k).to_string(),
        _ => String::new(),
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_utilisation<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, r: &ChipReport, util: &(u64, usize, Vec<Vec<f64>>), roles: &[CoreRole]) -> DrawResult<DB> {
    let step_ps = r.step_ps;
    crate::text::register_font();
    area.fill(&WHITE)?;
    let (w, used, act) = util;
    let mut groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for x in roles {
        groups.entry(group_of(&x.role)).or_default().push(x.core as usize);
    }
    let colours = role_colours(&groups.keys().cloned().collect::<Vec<_>>());
    let x_max = (*used as u64 * w) as f64 / step_ps as f64 / 1e6;
    let caption = format!("{title}: activity over time");
    let (plot, side) = titled_with_legend(area, &caption)?;
    let mut chart = ChartBuilder::on(&plot)
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..x_max.max(1e-9), 0f64..100f64)?;
    chart.configure_mesh().x_desc("million steps").y_desc("active % (mean of the role's cores)").label_style(("sans-serif", 13)).draw()?;
    let mut legend = vec![];
    for (i, (g, cores)) in groups.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..*used)
            .map(|b| {
                let x = ((b as u64 * w + w / 2) as f64) / step_ps as f64 / 1e6;
                let y = cores.iter().map(|&c| act[c][b]).sum::<f64>() / cores.len() as f64 * 100.0;
                (x, y)
            })
            .collect();
        let c = colours[i];
        // The legend gives the run's mean, as the tables do (not the mean of the bins).
        let mean = cores.iter().map(|&k| r.cores[k].activity).sum::<f64>() / cores.len() as f64 * 100.0;
        // Every other role dashed, so two roles at the same level both show.
        if i % 2 == 0 {
            chart.draw_series(LineSeries::new(pts, c.stroke_width(3)))?;
        } else {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2)))?;
        }
        legend.push((format!("{g} ({}): {mean:.1}%", cores.len()), c));
    }
    draw_legend(&side, legend)
}

/// A chart builder on `area` with `caption` on top, sized to fit.
fn captioned<'a, DB: DrawingBackend>(area: &'a DrawingArea<DB, Shift>, caption: &str) -> Result<ChartBuilder<'a, 'static, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let pt = crate::text::caption_size(area, caption, 30)?;
    let mut b = ChartBuilder::on(area);
    b.caption(caption, ("sans-serif", pt)).margin(15);
    Ok(b)
}

/// A chart area and its legend column.
type Split<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// The area under `caption`, split into the chart and a legend column to its
/// right, so no legend covers what is drawn.
fn titled_with_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, caption: &str) -> Result<Split<DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let pt = crate::text::caption_size(area, caption, 30)?;
    let area = area.titled(caption, ("sans-serif", pt))?;
    Ok(area.split_horizontally(area.dim_in_pixel().0 as i32 - LEGEND_WIDTH))
}

/// One row per item: a colour swatch and its label.
fn draw_legend<DB: DrawingBackend>(side: &DrawingArea<DB, Shift>, items: Vec<(String, RGBColor)>) -> DrawResult<DB> {
    for (k, (label, c)) in items.into_iter().enumerate() {
        let y = 30 + 22 * k as i32;
        side.draw(&Rectangle::new([(0, y), (12, y + 12)], c.filled()))?;
        side.draw(&Text::new(label, (18, y), ("sans-serif", 13).into_font()))?;
    }
    Ok(())
}

/// Pixels to the right of a chart for its legend.
const LEGEND_WIDTH: i32 = 170;

fn draw_power<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, r: &ChipReport, roles: &[CoreRole]) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
    let secs = r.seconds.max(1e-18);
    let mw = |c: usize| r.cores[c].energy_j / secs * 1e3;
    let mut groups: BTreeMap<String, f64> = BTreeMap::new();
    for x in roles {
        *groups.entry(group_of(&x.role)).or_default() += mw(x.core as usize);
    }
    let names: Vec<String> = groups.keys().cloned().collect();
    let colours = role_colours(&names);
    let gmax = groups.values().cloned().fold(0.0, f64::max).max(1e-9) * 1.15;
    let caption = format!("{title}: {:.2} mW in all ({:.1}% of max)", r.power_mw, r.power_pct_of_max);
    let mut chart = captioned(&top, &caption)?
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(slots(names.len()), 0f64..gmax)?;
    chart
        .configure_mesh()
        .y_desc("mW by role")
        .x_label_formatter(&|x| centre_label(x, |i| names.get(i).cloned().unwrap_or_default()))
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(names.iter().enumerate().map(|(i, n)| {
        let v = groups[n];
        let (left, right) = slot(i, names.len());
        let mut bar = Rectangle::new([(left, 0.0), (right, v)], colours[i].filled());
        bar.set_margin(0, 0, 8, 8);
        bar
    }))?;
    // Every value written above its bar, so roles of a few µW still show.
    let above = ("sans-serif", 12).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Bottom));
    chart.draw_series(names.iter().enumerate().map(|(i, n)| Text::new(format!("{:.3}", groups[n]), (SegmentValue::CenterOf(i), groups[n]), above.clone())))?;
    let cmax = (0..r.cores.len()).map(mw).fold(0.0, f64::max).max(1e-9) * 1.45;
    let mut chart = ChartBuilder::on(&bottom)
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0u32..r.cores.len() as u32, 0f64..cmax)?;
    chart.configure_mesh().x_desc("core").y_desc("mW by core").label_style(("sans-serif", 13)).draw()?;
    chart.draw_series((0..r.cores.len()).map(|c| {
        let g = roles.iter().find(|x| x.core as usize == c).map(|x| group_of(&x.role));
        let colour = g.and_then(|g| names.iter().position(|n| *n == g)).map(|k| colours[k]).unwrap_or(RGBColor(200, 200, 200));
        Rectangle::new([(c as u32, 0.0), (c as u32 + 1, mw(c))], colour.filled())
    }))?;
    // Each programmed core's role, upright above its bar.
    let upright = ("sans-serif", 10).into_font().transform(FontTransform::Rotate270).color(&BLACK);
    chart.draw_series(roles.iter().map(|x| {
        let c = x.core as usize;
        let name: String = x.role.chars().take(20).collect();
        Text::new(name, (c as u32, mw(c) + cmax * 0.01), upright.clone())
    }))?;
    Ok(())
}

/// The programmed cores as chart rows, by id, and how many rows (at least 1).
fn core_rows(roles: &[CoreRole]) -> (Vec<&CoreRole>, usize) {
    let mut rows: Vec<&CoreRole> = roles.iter().collect();
    rows.sort_by_key(|x| x.core);
    let n = rows.len().max(1);
    (rows, n)
}

/// A row's label, "17 pe1", the first core at the top.
fn core_row_label(rows: &[&CoreRole], y: &SegmentValue<usize>) -> String {
    let n = rows.len().max(1);
    centre_label(y, |i| rows.get(n - 1 - i).map(|x| format!("{} {}", x.core, x.role)).unwrap_or_default())
}

/// Who is on each side of a core: the role on the neighbouring core, or
/// the devices at the edge.
fn peer(r: &ChipReport, grid: &Board, roles: &[CoreRole], core: CoreId, side: Side) -> String {
    match grid.neighbour(core, side) {
        Some(n) => roles.iter().find(|x| x.core == n.0).map_or_else(|| format!("core {n}"), |x| x.role.clone()),
        None => {
            let devs: Vec<&str> = r.devices.iter().filter(|d| d.core == core).map(|d| d.name.as_str()).collect();
            if devs.is_empty() { "the edge".to_string() } else { devs.join("/") }
        }
    }
}

fn draw_ports<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, r: &ChipReport, grid: &Board, roles: &[CoreRole]) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let end = r.end_ps.max(1) as f64;
    let kinds: Vec<(Side, bool)> = Side::ALL.iter().flat_map(|&s| [(s, true), (s, false)]).collect();
    let wait = |core: CoreId, (side, read): (Side, bool)| -> f64 {
        let port = grid.port_of(core, side).name();
        r.cores[core.0 as usize].wait_by_port.get(port).map_or(0, |w| if read { w.read_ps } else { w.write_ps }) as f64 / end * 100.0
    };
    let (rows, n) = core_rows(roles);
    let caption = format!("{title}: where each core waits, by compass side and peer");
    let (plot, side) = titled_with_legend(area, &caption)?;
    let mut chart = ChartBuilder::on(&plot)
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(130)
        .build_cartesian_2d(0f64..100f64, slots(n))?;
    chart
        .configure_mesh()
        .x_desc("% of the run suspended")
        .y_label_formatter(&|y| core_row_label(&rows, y))
        .y_labels(n)
        .label_style(("sans-serif", 12))
        .draw()?;
    let mut legend = vec![];
    for (k, &(s, read)) in kinds.iter().enumerate() {
        let c = colour(k);
        chart.draw_series(rows.iter().enumerate().map(|(i, x)| {
            let core = CoreId(x.core);
            let below: f64 = kinds[..k].iter().map(|&kd| wait(core, kd)).sum();
            let (lo, hi) = slot(n - 1 - i, n);
            let mut bar = Rectangle::new([(below, lo), (below + wait(core, (s, read)), hi)], c.filled());
            bar.set_margin(3, 3, 0, 0);
            bar
        }))?;
        legend.push((format!("{} {}", s.name(), if read { "read" } else { "write" }), c));
    }
    let grey = RGBColor(200, 200, 200);
    chart.draw_series(rows.iter().enumerate().map(|(i, x)| {
        let c = &r.cores[x.core as usize];
        let below = c.suspended_ps as f64 / end * 100.0;
        let (lo, hi) = slot(n - 1 - i, n);
        let mut bar = Rectangle::new([(below, lo), ((below + c.idle_ps as f64 / end * 100.0).min(100.0), hi)], grey.filled());
        bar.set_margin(3, 3, 0, 0);
        bar
    }))?;
    if rows.iter().any(|x| r.cores[x.core as usize].idle_ps > 0) {
        legend.push(("idle (waiting for code)".to_string(), grey));
    }
    // Beside each bar, the wait that dominates it and who is at the other end.
    let style = ("sans-serif", 11).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    chart.draw_series(rows.iter().enumerate().filter_map(|(i, x)| {
        let core = CoreId(x.core);
        let (kd, pct) = kinds.iter().map(|&kd| (kd, wait(core, kd))).max_by(|a, b| a.1.total_cmp(&b.1))?;
        let total = r.cores[x.core as usize].suspended_ps as f64 / end * 100.0;
        (pct >= 1.0).then(|| {
            let (s, read) = kd;
            let what = if read { format!("reading {} from {}", s.name(), peer(r, grid, roles, core, s)) } else { format!("writing {} to {}", s.name(), peer(r, grid, roles, core, s)) };
            Text::new(format!(" {what}: {pct:.0}%"), (total.min(70.0), SegmentValue::CenterOf(n - 1 - i)), style.clone())
        })
    }))?;
    draw_legend(&side, legend)
}

/// Draw `$draw(&area)` on a PNG and an SVG of `$size`; gives (PNG bytes, SVG text).
macro_rules! render {
    ($size:expr, $draw:expr) => {{
        let (w, h) = $size;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            $draw(&area).map_err(|e| e.to_string())?;
            area.present().map_err(|e| e.to_string())?;
        }
        let mut svg = String::new();
        {
            let area = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            $draw(&area).map_err(|e| e.to_string())?;
            area.present().map_err(|e| e.to_string())?;
        }
        Ok((crate::heatmap::encode_png(w, h, &rgb), svg))
    }};
}

/// Activity over time by role group, from a finished [`Utilisation`] of the run `r`.
pub fn utilisation(title: &str, r: &ChipReport, util: &(u64, usize, Vec<Vec<f64>>), roles: &[CoreRole]) -> Result<(Vec<u8>, String), String> {
    render!((1100u32, 550u32), |a: &DrawingArea<_, Shift>| draw_utilisation(a, title, r, util, roles))
}

/// Activity of every programmed core over time, one row a core: where a
/// mean over a role hides one stalled core, this shows it.
pub fn activity_map(title: &str, step_ps: u64, util: &(u64, usize, Vec<Vec<f64>>), roles: &[CoreRole], theme: crate::heatmap::Theme) -> Result<(Vec<u8>, String), String> {
    let h = (110 + 18 * roles.len() as u32).max(300);
    render!((1100u32, h), |a: &DrawingArea<_, Shift>| draw_activity_map(a, title, step_ps, util, roles, theme))
}

fn draw_activity_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    step_ps: u64,
    util: &(u64, usize, Vec<Vec<f64>>),
    roles: &[CoreRole],
    theme: crate::heatmap::Theme,
) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let (w, used, act) = util;
    let (rows, n) = core_rows(roles);
    // At most 300 columns: neighbouring bins merged, so the SVG stays small.
    let merge = used.div_ceil(300).max(1);
    let cols = used.div_ceil(merge).max(1);
    let col_steps = (*w * merge as u64) as f64 / step_ps as f64 / 1e6;
    let caption = format!("{title}: each core's activity over time");
    let mut chart = captioned(area, &caption)?
        .x_label_area_size(40)
        .y_label_area_size(130)
        .build_cartesian_2d(0f64..(cols as f64 * col_steps).max(1e-9), slots(n))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("million steps (colour: share of each interval the core was active, as in the heatmap)")
        .y_label_formatter(&|y| core_row_label(&rows, y))
        .y_labels(n)
        .label_style(("sans-serif", 11))
        .draw()?;
    chart.draw_series(rows.iter().enumerate().flat_map(|(i, x)| {
        let bins = &act[x.core as usize];
        (0..cols).map(move |k| {
            let part = &bins[k * merge..((k + 1) * merge).min(*used)];
            let a = part.iter().sum::<f64>() / part.len().max(1) as f64;
            let (lo, hi) = slot(n - 1 - i, n);
            Rectangle::new([(k as f64 * col_steps, lo), ((k + 1) as f64 * col_steps, hi)], theme.colour(a).filled())
        })
    }))?;
    Ok(())
}

/// Per pixel of a depth map against the truth: unknown, within one
/// disparity, or off by more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelCheck {
    /// No truth here.
    Unknown,
    /// Within one disparity of the truth.
    Good,
    /// Off by more than one.
    Bad,
}

/// `depth.map.png`: the depth map in colour with a labelled disparity bar
/// (0..`disparities` − 1), and beside it, when `errors` is given, where it is
/// off the ground truth by more than one disparity.
pub fn depth_figure(title: &str, (w, h): (usize, usize), depth: &[u8], disparities: u8, errors: Option<&[PixelCheck]>) -> Result<Vec<u8>, String> {
    let scale = (700 / w.max(1)).clamp(1, 4) as i32;
    let panel = (w as i32 * scale, h as i32 * scale);
    let panels = if errors.is_some() { 2 } else { 1 };
    let (width, height) = ((panel.0 * panels + 60 * panels + 40) as u32, (panel.1 + 150) as u32);
    let mut rgb = vec![0u8; (width * height * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        draw_depth(&area, title, (w, h), depth, disparities, errors, scale, panel).map_err(|e| e.to_string())?;
        area.present().map_err(|e| e.to_string())?;
    }
    Ok(crate::heatmap::encode_png(width, height, &rgb))
}

#[allow(clippy::too_many_arguments)]
fn draw_depth<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    (w, h): (usize, usize),
    depth: &[u8],
    disparities: u8,
    errors: Option<&[PixelCheck]>,
    scale: i32,
    panel: (i32, i32),
) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let pt = crate::text::caption_size(area, title, 40)?;
    area.draw(&Text::new(title.to_string(), (20, 10), ("sans-serif", pt).into_font()))?;
    let top = 50;
    let max = disparities.max(2) - 1;
    let colour = |d: u8| crate::heatmap::colour(d.min(max) as f64 / max as f64);
    let label = ("sans-serif", 14).into_font();
    area.draw(&Text::new("disparity (pixels)", (20, top - 18), label.clone()))?;
    for y in 0..h {
        for x in 0..w {
            let c = colour(depth[y * w + x]);
            let (px, py) = (20 + x as i32 * scale, top + y as i32 * scale);
            area.draw(&Rectangle::new([(px, py), (px + scale, py + scale)], c.filled()))?;
        }
    }
    // The colour bar, one box a disparity, labelled every box while the
    // labels fit (about 24 px each), else every 2nd, 4th or 8th.
    let bar_y = top + panel.1 + 20;
    let step = (panel.0 / (max as i32 + 1)).max(2);
    let every = [1, 2, 4, 8, 16].into_iter().find(|k| step * k >= 24).unwrap_or(16);
    for d in 0..=max {
        let x = 20 + d as i32 * step;
        area.draw(&Rectangle::new([(x, bar_y), (x + step, bar_y + 16)], colour(d).filled()))?;
        // Every `every`th, and the last (its neighbour left out when too near).
        if (d as i32 % every == 0 && (max - d) as i32 >= every) || d == max {
            area.draw(&Text::new(d.to_string(), (x + step / 2 - 4, bar_y + 20), ("sans-serif", 12).into_font()))?;
        }
    }
    if let Some(err) = errors {
        let x0 = 20 + panel.0 + 60;
        let (bad, known) = (err.iter().filter(|e| **e == PixelCheck::Bad).count(), err.iter().filter(|e| **e != PixelCheck::Unknown).count());
        let pct = bad as f64 * 100.0 / known.max(1) as f64;
        area.draw(&Text::new(format!("off the ground truth by more than 1: {pct:.2}% of {known} known pixels"), (x0, top - 18), label))?;
        let (good, wrong, unknown) = (RGBColor(200, 200, 200), RGBColor(220, 30, 30), RGBColor(40, 40, 40));
        for y in 0..h {
            for x in 0..w {
                let c = match err[y * w + x] {
                    PixelCheck::Unknown => unknown,
                    PixelCheck::Good => good,
                    PixelCheck::Bad => wrong,
                };
                let (px, py) = (x0 + x as i32 * scale, top + y as i32 * scale);
                area.draw(&Rectangle::new([(px, py), (px + scale, py + scale)], c.filled()))?;
            }
        }
        for (k, (c, what)) in [(good, "within 1"), (wrong, "off by more"), (unknown, "no truth")].into_iter().enumerate() {
            let x = x0 + k as i32 * 140;
            area.draw(&Rectangle::new([(x, bar_y), (x + 16, bar_y + 16)], c.filled()))?;
            area.draw(&Text::new(what, (x + 22, bar_y), ("sans-serif", 13).into_font()))?;
        }
    }
    Ok(())
}

/// Power by role group and by core.
pub fn power(title: &str, r: &ChipReport, roles: &[CoreRole]) -> Result<(Vec<u8>, String), String> {
    render!((1100u32, 700u32), |a: &DrawingArea<_, Shift>| draw_power(a, title, r, roles))
}

/// Suspended time by compass side and direction, one row a programmed
/// core, the dominant wait and its peer named beside each bar.
pub fn ports(title: &str, r: &ChipReport, grid: &Board, roles: &[CoreRole]) -> Result<(Vec<u8>, String), String> {
    let h = (120 + 22 * roles.len() as u32).max(360);
    render!((1100u32, h), |a: &DrawingArea<_, Shift>| draw_ports(a, title, r, grid, roles))
}

fn draw_obstacles<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, tiles: Option<&[u32]>, totals: &[u32], winner: usize) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let (top, bottom) = match tiles {
        Some(_) => area.split_vertically(area.dim_in_pixel().1 * 45 / 100),
        None => (area.clone(), area.clone()),
    };
    if let Some(t) = tiles {
        // The tile map, like the paper's Figure 13: 4 bands x 12 stripes, black (no white pixels) to red (the most).
        let max = t.iter().copied().max().unwrap_or(0).max(1) as f64;
        let caption = format!("{title}: white pixels per tile");
        let mut chart = captioned(&top, &caption)?
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(slots(12), slots(4))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("stripe")
            .y_desc("band (top at the top)")
            .x_label_formatter(&|x| centre_label(x, |k| k + 1))
            .y_label_formatter(&|y| centre_label(y, |k| 4 - k))
            .label_style(("sans-serif", 13))
            .draw()?;
        chart.draw_series(t.iter().enumerate().map(|(i, &v)| {
            let (band, k) = (i / 12, i % 12);
            let (x0, x1) = slot(k, 12);
            let (y0, y1) = slot(3 - band, 4);
            Rectangle::new([(x0, y0), (x1, y1)], crate::heatmap::colour(v as f64 / max).filled())
        }))?;
        // Each tile's count, dark on bright tiles and light on dark ones.
        chart.draw_series(t.iter().enumerate().map(|(i, &v)| {
            let (band, k) = (i / 12, i % 12);
            let ink = if v as f64 / max > 0.6 { BLACK } else { WHITE };
            let style = ("sans-serif", 13).into_font().color(&ink).pos(Pos::new(HPos::Center, VPos::Center));
            Text::new(v.to_string(), (SegmentValue::CenterOf(k), SegmentValue::CenterOf(3 - band)), style)
        }))?;
    }
    // The stripe histogram, like Figure 11, the winner in yellow.
    let max = totals.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let caption = format!("{title}: white pixels per stripe; winner stripe {}", winner + 1);
    let mut chart = captioned(&bottom, &caption)?
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(slots(totals.len()), 0f64..max)?;
    chart
        .configure_mesh()
        .x_desc("stripe (the winner, the clearest, marked)")
        .y_desc("white pixels")
        .x_label_formatter(&|x| centre_label(x, |k| k + 1))
        .y_label_formatter(&|v| crate::group(v.round() as u64))
        .label_style(("sans-serif", 13))
        .draw()?;
    // The winner's slot outlined and named, even when its count is 0.
    if winner < totals.len() {
        let (left, right) = slot(winner, totals.len());
        let mut frame = Rectangle::new([(left, 0.0), (right, max)], RGBColor(240, 190, 30).stroke_width(3));
        frame.set_margin(0, 0, 3, 3);
        chart.draw_series(std::iter::once(frame))?;
        let style = ("sans-serif", 14).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Top));
        chart.draw_series(std::iter::once(Text::new("winner", (SegmentValue::CenterOf(winner), max * 0.97), style)))?;
    }
    chart.draw_series(totals.iter().enumerate().map(|(k, &v)| {
        let c = if k == winner { RGBColor(240, 190, 30) } else { RGBColor(120, 120, 130) };
        let (left, right) = slot(k, totals.len());
        let mut bar = Rectangle::new([(left, 0.0), (right, v as f64)], c.filled());
        bar.set_margin(0, 0, 6, 6);
        bar
    }))?;
    Ok(())
}

/// The obstacle-avoidance picture: the 4x12 tile map when there are tiles
/// (Figure 13), and the stripe histogram with the winner marked (Figure 11).
pub fn obstacles(title: &str, tiles: Option<&[u32]>, totals: &[u32], winner: usize) -> Result<(Vec<u8>, String), String> {
    let h = if tiles.is_some() { 800u32 } else { 450 };
    render!((1000u32, h), |a: &DrawingArea<_, Shift>| draw_obstacles(a, title, tiles, totals, winner))
}

/// One run of a sweep on the steps-energy plane.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// What the point is labelled with (the run's axis values).
    pub label: String,
    /// Energy of the run, mJ.
    pub mj: f64,
    /// Steps of the run.
    pub steps: u64,
}

/// The runs on the Pareto front of (energy, steps), both minimised: no other
/// run is at least as good in both and better in one. Indices, by energy.
pub fn pareto_front(points: &[SweepPoint]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let p = &points[i];
            !points.iter().any(|q| q.mj <= p.mj && q.steps <= p.steps && (q.mj < p.mj || q.steps < p.steps))
        })
        .collect();
    front.sort_by(|&a, &b| points[a].mj.total_cmp(&points[b].mj).then(points[a].steps.cmp(&points[b].steps)));
    front
}

/// `text` in lines of at most `width` characters, broken at spaces; the
/// lines after the first indented.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = vec![];
    let mut cur = String::new();
    for word in text.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
            cur.push_str("    ");
        }
        if !cur.is_empty() && !cur.ends_with("    ") {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    lines.push(cur);
    lines
}

/// Width of the pareto chart's plot; the legend takes the rest.
const PARETO_PLOT_W: u32 = 760;

/// The points of `points` that differ (runs with the same figures, energy
/// to 1e-9, share one), in order: each with the runs' labels and whether it
/// is on the front.
fn pareto_groups<'a>(points: &'a [SweepPoint], front: &[usize]) -> Vec<(usize, Vec<&'a str>, bool)> {
    let mut groups = vec![];
    for (i, p) in points.iter().enumerate() {
        let same_as = |q: &SweepPoint| q.steps == p.steps && (q.mj - p.mj).abs() <= p.mj.abs() * 1e-9;
        if points[..i].iter().any(same_as) {
            continue;
        }
        let same: Vec<usize> = (i..points.len()).filter(|&k| same_as(&points[k])).collect();
        let on = same.iter().any(|k| front.contains(k));
        groups.push((i, same.iter().map(|&k| points[k].label.as_str()).collect(), on));
    }
    groups
}

fn draw_pareto<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, points: &[SweepPoint]) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let front = pareto_front(points);
    let (plot, legend) = area.split_horizontally(PARETO_PLOT_W);
    let (x0, x1) = points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.mj), b.max(p.mj)));
    let (y0, y1) = points.iter().fold((u64::MAX, 0), |(a, b), p| (a.min(p.steps), b.max(p.steps)));
    // Padding from the spread, so close points stay apart; a small floor for one point.
    let pad_x = ((x1 - x0) * 0.12).max(x1.abs() * 0.002).max(1e-6);
    let pad_y = (((y1 - y0) as f64) * 0.12).max(y1 as f64 * 0.002).max(1.0);
    let caption = format!("{title}: steps against energy, {} runs, Pareto front in red", points.len());
    let mut chart = captioned(&plot, &caption)?
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d((x0 - pad_x)..(x1 + pad_x), (y0 as f64 - pad_y).max(0.0)..(y1 as f64 + pad_y))?;
    chart
        .configure_mesh()
        .x_desc("energy per frame or run (mJ)")
        .y_desc("steps per frame or run")
        // Spaces between thousands: at this size a comma reads as a decimal point.
        .y_label_formatter(&|v| crate::group(*v as u64).replace(',', " "))
        .label_style(("sans-serif", 13))
        .draw()?;
    let red = RGBColor(200, 40, 40);
    let blue = RGBColor(70, 90, 160);
    chart.draw_series(LineSeries::new(front.iter().map(|&i| (points[i].mj, points[i].steps as f64)), red.stroke_width(2)))?;
    // Each point carries a number, its runs' labels go into the legend
    // beside the chart: long labels of points at equal steps cannot pile up.
    let groups = pareto_groups(points, &front);
    let number = ("sans-serif", 12).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Bottom));
    for (n, (i, _, on)) in groups.iter().enumerate() {
        let p = &points[*i];
        let c = if *on { red } else { blue };
        chart.draw_series(std::iter::once(Circle::new((p.mj, p.steps as f64), 5, c.filled())))?;
        chart.draw_series(std::iter::once(Text::new(format!(" {}", n + 1), (p.mj, p.steps as f64), number.clone())))?;
    }
    let (_, h) = legend.dim_in_pixel();
    let line = 15i32;
    let rows = ((h as i32 - 60) / line).max(2);
    let style = |c: RGBColor| ("sans-serif", 12).into_font().color(&c).pos(Pos::new(HPos::Left, VPos::Center));
    legend.draw(&Text::new("runs (red: on the front)", (8, 40), style(BLACK)))?;
    let mut row = 0;
    for (n, (_, labels, on)) in groups.iter().enumerate() {
        let lines = wrap(&format!("{}  {}", n + 1, labels.join("; ")), 50);
        // Room for this point's lines, and for the line that says what is left.
        if row + lines.len() as i32 > rows - i32::from(n + 1 < groups.len()) {
            let more = groups.len() - n;
            legend.draw(&Text::new(format!("... {more} more points: sweep.md lists every run"), (8, 60 + line * row), style(BLACK)))?;
            break;
        }
        for l in lines {
            legend.draw(&Text::new(l, (8, 60 + line * row), style(if *on { red } else { blue })))?;
            row += 1;
        }
    }
    Ok(())
}

/// Steps against energy for every run of a sweep, the Pareto front marked
/// and every point labelled.
pub fn pareto(title: &str, points: &[SweepPoint]) -> Result<(Vec<u8>, String), String> {
    if points.is_empty() {
        return Err("no run gave figures to plot".into());
    }
    render!((1100u32, 700u32), |a: &DrawingArea<_, Shift>| draw_pareto(a, title, points))
}

/// One bar of [`sweep_axis`]: the runs at one value of an axis.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisBar {
    /// The axis value.
    pub label: String,
    /// The figure's mean over the runs.
    pub mean: f64,
    /// Its least and greatest value over the runs.
    pub min: f64,
    /// See `min`.
    pub max: f64,
    /// How many runs there are at this value.
    pub runs: usize,
}

fn draw_axis<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, figure: &str, bars: &[AxisBar]) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let top = bars.iter().map(|b| b.max.max(b.mean)).fold(0.0, f64::max).max(1e-9);
    let low = bars.iter().map(|b| b.min.min(b.mean)).fold(f64::MAX, f64::min).min(top);
    // Bars that differ by a few per cent look equal from 0: then the axis
    // starts near the lowest, and its label says so.
    let (floor, desc) = if low > 0.0 && (top - low) / top < 0.05 {
        let floor = low - (top - low).max(top * 0.002) * 2.0;
        (floor, format!("{figure}, axis from {}", crate::figure(floor)))
    } else {
        (0.0, figure.to_string())
    };
    let max = top + (top - floor) * 0.15;
    let mut chart = captioned(area, title)?
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(slots(bars.len()), floor..max)?;
    chart
        .configure_mesh()
        .y_desc(desc)
        .y_label_formatter(&|v| crate::figure(*v))
        .x_label_formatter(&|x| centre_label(x, |i| bars.get(i).map(|b| b.label.clone()).unwrap_or_default()))
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(bars.iter().enumerate().map(|(i, b)| {
        let (left, right) = slot(i, bars.len());
        let mut bar = Rectangle::new([(left, floor), (right, b.mean)], colour(i).filled());
        bar.set_margin(0, 0, 10, 10);
        bar
    }))?;
    // The spread of several runs: a line from the least to the greatest,
    // capped at both ends.
    let spread_of = |b: &AxisBar| b.runs > 1 && b.max > b.min;
    let spread: Vec<(usize, &AxisBar)> = bars.iter().enumerate().filter(|(_, b)| spread_of(b)).collect();
    chart.draw_series(spread.iter().map(|(i, b)| PathElement::new(vec![(SegmentValue::CenterOf(*i), b.min), (SegmentValue::CenterOf(*i), b.max)], BLACK.stroke_width(2))))?;
    chart.draw_series(spread.iter().flat_map(|(i, b)| [b.min, b.max].map(|v| EmptyElement::at((SegmentValue::CenterOf(*i), v)) + PathElement::new(vec![(-8, 0), (8, 0)], BLACK.stroke_width(2)))))?;
    // Above each bar its mean; where the runs at the value differ, their
    // count beside it and their range on a line below, so that a label stays
    // about as wide as its bar's slot.
    let above = ("sans-serif", 13).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Bottom));
    chart.draw_series(bars.iter().enumerate().map(|(i, b)| {
        let (text, lift) = if spread_of(b) { (format!("{}, {} runs", crate::figure(b.mean), b.runs), -16) } else { (crate::figure(b.mean), 0) };
        EmptyElement::at((SegmentValue::CenterOf(i), b.max.max(b.mean))) + Text::new(text, (0, lift), above.clone())
    }))?;
    chart.draw_series(spread.iter().map(|(i, b)| Text::new(format!("{} to {}", crate::figure(b.min), crate::figure(b.max)), (SegmentValue::CenterOf(*i), b.max), above.clone())))?;
    Ok(())
}

/// The least width a bar of [`sweep_axis`] gets: room for a value such as
/// `placement-wta-unrolled.json` or `1,284,942 to 4,234,320` under or above it.
const AXIS_SLOT_PX: u32 = 200;

/// One axis of a sweep: the mean of `figure` over the runs at each of the
/// axis's values, with the spread where there are several. The chart is
/// 900 pixels wide, wider when its bars would be narrower than
/// [`AXIS_SLOT_PX`], so that their labels never run into each other.
pub fn sweep_axis(title: &str, figure: &str, bars: &[AxisBar]) -> Result<(Vec<u8>, String), String> {
    let width = (bars.len() as u32 * AXIS_SLOT_PX + 120).max(900);
    render!((width, 500u32), |a: &DrawingArea<_, Shift>| draw_axis(a, title, figure, bars))
}

#[cfg(test)]
mod sweep_tests {
    use super::*;

    /// Points at equal steps with long labels: every label is written once,
    /// in the legend beside the plot, and each point carries only its number.
    #[test]
    fn pareto_labels_go_into_a_legend() {
        let pts: Vec<SweepPoint> = (0..6).map(|i| SweepPoint { label: format!("placement=placement-wta-{i}.json profile=s40c18"), mj: 1.0 + f64::from(i) * 0.01, steps: 1000 }).collect();
        let (_, svg) = pareto("t", &pts).unwrap();
        for p in &pts {
            let at: Vec<usize> = svg.match_indices(&p.label).map(|(k, _)| k).collect();
            assert_eq!(at.len(), 1, "{} once", p.label);
            let tag = &svg[svg[..at[0]].rfind("<text").unwrap()..at[0]];
            let x: f64 = tag.split("x=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
            assert!(x >= f64::from(PARETO_PLOT_W), "{} is in the legend, at x {x}", p.label);
        }
    }

    #[test]
    fn the_front_keeps_only_undominated_runs() {
        let p = |label: &str, mj: f64, steps: u64| SweepPoint { label: label.into(), mj, steps };
        let pts = [p("a", 1.0, 100), p("b", 2.0, 50), p("c", 2.0, 120), p("d", 3.0, 40), p("e", 1.5, 100)];
        assert_eq!(pareto_front(&pts), [0, 1, 3]);
    }
}

/// One role's bar pair in [`critical_path`]: its name, its share of the
/// critical path and its busy share of the run, both %.
#[derive(Clone, Debug, PartialEq)]
pub struct PathShare {
    /// The role.
    pub role: String,
    /// Its time on the critical path, % of the path.
    pub critical_pct: f64,
    /// Its time executing, % of the run.
    pub busy_pct: f64,
}

fn draw_critical_path<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, rows: &[PathShare]) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let n = rows.len().max(1);
    let label = |y: &SegmentValue<usize>| centre_label(y, |i| rows.get(n - 1 - i).map(|r| r.role.clone()).unwrap_or_default());
    let caption = format!("{title}: critical path by role (red) beside busy time (grey)");
    let mut chart = captioned(area, &caption)?.x_label_area_size(40).y_label_area_size(150).build_cartesian_2d(0f64..100f64, slots(n))?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_desc("% of the critical path (red), % of the run busy (grey)")
        .y_labels(n)
        .y_label_formatter(&label)
        .label_style(("sans-serif", 13))
        .draw()?;
    let bar = |i: usize, upper: bool, v: f64, colour: RGBColor| {
        let k = n - 1 - i;
        let (y0, y1) = if upper { (SegmentValue::Exact(k), SegmentValue::CenterOf(k)) } else { (SegmentValue::CenterOf(k), SegmentValue::Exact(k + 1)) };
        let mut r = Rectangle::new([(0.0, y0), (v.clamp(0.0, 100.0), y1)], colour.filled());
        r.set_margin(if upper { 0 } else { 3 }, if upper { 3 } else { 0 }, 0, 0);
        r
    };
    chart.draw_series(rows.iter().enumerate().map(|(i, r)| bar(i, false, r.critical_pct, RGBColor(200, 30, 30))))?;
    chart.draw_series(rows.iter().enumerate().map(|(i, r)| bar(i, true, r.busy_pct, RGBColor(150, 150, 150))))?;
    let right = ("sans-serif", 11).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    chart.draw_series(rows.iter().enumerate().map(|(i, r)| Text::new(format!(" {:.1} % / {:.1} %", r.critical_pct, r.busy_pct), (r.critical_pct.max(r.busy_pct).min(80.0), SegmentValue::CenterOf(n - 1 - i)), right.clone())))?;
    Ok(())
}

/// Each role's share of the critical path beside its busy share of the
/// run, one row a role, in the order given.
pub fn critical_path(title: &str, rows: &[PathShare]) -> Result<(Vec<u8>, String), String> {
    let h = (120 + 24 * rows.len() as u32).max(360);
    render!((1100u32, h), |a: &DrawingArea<_, Shift>| draw_critical_path(a, title, rows))
}

fn draw_latency<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, what: &str, d: &crate::noc::Distribution) -> DrawResult<DB> {
    crate::text::register_font();
    area.fill(&WHITE)?;
    let top = d.histogram.iter().map(|b| b.2).max().unwrap_or(1).max(1) as f64;
    let (x0, x1) = (d.min as f64, d.histogram.last().map_or(d.max + 1, |b| b.1) as f64);
    let caption = format!("{title}: {what}, {} samples", crate::group(d.count));
    // Room on the right for the last percentile's name.
    let x1 = x1.max(x0 + 1.0);
    let mut chart = captioned(area, &caption)?.x_label_area_size(45).y_label_area_size(90).build_cartesian_2d(x0..x1 + (x1 - x0) * 0.1, 0f64..top * 1.2)?;
    chart
        .configure_mesh()
        .x_desc("latency (steps)")
        .y_desc("samples")
        .x_label_formatter(&|v| crate::group(v.max(0.0).round() as u64))
        .y_label_formatter(&|v| crate::figure(*v))
        .label_style(("sans-serif", 13))
        .draw()?;
    let blue = RGBColor(70, 110, 190);
    chart.draw_series(d.histogram.iter().map(|&(a, b, n)| {
        let mut r = Rectangle::new([(a as f64, 0.0), (b as f64, n as f64)], blue.filled());
        r.set_margin(0, 0, 1, 1);
        r
    }))?;
    // The percentiles as lines across the bars, each named at its top.
    let red = RGBColor(200, 40, 40);
    let label = ("sans-serif", 12).into_font().color(&red).pos(Pos::new(HPos::Left, VPos::Top));
    for (k, (name, v)) in [("p50", d.p50), ("p90", d.p90), ("p99", d.p99), ("max", d.max)].into_iter().enumerate() {
        let x = v as f64 + 0.5;
        chart.draw_series(std::iter::once(PathElement::new(vec![(x, 0.0), (x, top * 1.2)], red.stroke_width(1))))?;
        chart.draw_series(std::iter::once(Text::new(format!(" {name} {}", crate::figure(v as f64)), (x, top * (1.18 - 0.06 * k as f64)), label.clone())))?;
    }
    Ok(())
}

/// A latency distribution as a histogram, its percentiles marked.
pub fn latency(title: &str, what: &str, d: &crate::noc::Distribution) -> Result<(Vec<u8>, String), String> {
    render!((1000u32, 500u32), |a: &DrawingArea<_, Shift>| draw_latency(a, title, what, d))
}
