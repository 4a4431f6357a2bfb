//! The activity heatmap, like the paper's Figures 6 and 9: each core a cell
//! coloured by how active it was (a "hot" ramp, black through red and
//! orange to yellow, so 36 % and 56 % differ; ticks under the colour bar),
//! labelled with its role and activity; relays outlined; arrows between
//! neighbours and to the devices at the chip's edge, as wide as the words
//! they moved (a legend gives the scale); the steps and the share of maximum
//! power in the caption. Two themes: dark (the default, as on screen) and
//! light (for print: white ground, a white-to-red ramp, dark arrows).

use plotters::coord::Shift;
use plotters::prelude::*;
use crate::group;
use s40_engine::stats::PortWords;
use s40_engine::{ChipReport, CoreId, CoreReport, Grid, Side};

/// Cell size in pixels.
const CELL: (i32, i32) = (150, 100);
/// Room around the grid, for the device arrows.
const MARGIN: i32 = 44;
const CAPTION: i32 = 70;

/// The look of the heatmap.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Theme {
    /// Dark ground, black-to-yellow cells (as on screen).
    #[default]
    Dark,
    /// White ground, white-to-red cells, for print.
    Light,
}

impl std::str::FromStr for Theme {
    type Err = String;
    fn from_str(s: &str) -> Result<Theme, String> {
        match s {
            "dark" => Ok(Theme::Dark),
            "light" => Ok(Theme::Light),
            other => Err(format!("`{other}` is not a theme (dark, light)")),
        }
    }
}

struct Palette {
    ground: RGBColor,
    ink: RGBColor,
    arrow: RGBColor,
    border: RGBColor,
    relay: RGBColor,
}

impl Theme {
    fn palette(self) -> Palette {
        match self {
            Theme::Dark => Palette { ground: RGBColor(40, 40, 48), ink: WHITE, arrow: RGBColor(120, 220, 255), border: RGBColor(90, 90, 100), relay: RGBColor(255, 90, 220) },
            Theme::Light => Palette { ground: WHITE, ink: BLACK, arrow: RGBColor(20, 60, 160), border: RGBColor(150, 150, 150), relay: RGBColor(200, 0, 160) },
        }
    }

    /// The colour of a cell `activity` (0..1) active.
    pub fn colour(self, activity: f64) -> RGBColor {
        let a = activity.clamp(0.0, 1.0);
        let mix = |p: (f64, f64, f64), q: (f64, f64, f64), t: f64| RGBColor((p.0 + (q.0 - p.0) * t).round() as u8, (p.1 + (q.1 - p.1) * t).round() as u8, (p.2 + (q.2 - p.2) * t).round() as u8);
        let stops: &[(f64, (f64, f64, f64))] = match self {
            Theme::Dark => &[(0.0, (0.0, 0.0, 0.0)), (0.45, (200.0, 0.0, 0.0)), (0.75, (255.0, 140.0, 0.0)), (1.0, (255.0, 240.0, 60.0))],
            Theme::Light => &[(0.0, (250.0, 250.0, 250.0)), (0.4, (250.0, 190.0, 150.0)), (0.75, (230.0, 80.0, 40.0)), (1.0, (140.0, 0.0, 0.0))],
        };
        let k = stops.windows(2).position(|w| a <= w[1].0).unwrap_or(stops.len() - 2);
        let ((t0, c0), (t1, c1)) = (stops[k], stops[k + 1]);
        mix(c0, c1, (a - t0) / (t1 - t0))
    }

    /// Text on a cell of `activity`: light on dark cells, dark on light ones.
    fn text_on(self, activity: f64) -> RGBColor {
        let RGBColor(r, g, b) = self.colour(activity);
        if 0.299 * r as f64 + 0.587 * g as f64 + 0.114 * b as f64 > 140.0 { BLACK } else { WHITE }
    }
}

/// Image size for `grid`.
pub fn size(grid: Grid) -> (u32, u32) {
    (
        (grid.columns as i32 * CELL.0 + 2 * MARGIN) as u32,
        (grid.rows as i32 * CELL.1 + 2 * MARGIN + CAPTION) as u32,
    )
}

/// The colour of a cell `activity` (0..1) active, in the dark theme.
pub fn colour(activity: f64) -> RGBColor {
    Theme::Dark.colour(activity)
}

/// The pixel at the centre of a core's cell (row 0 at the bottom, as on the chip).
pub fn centre(grid: Grid, id: CoreId) -> (i32, i32) {
    let (x, y) = grid.pos(id);
    let row_from_top = grid.rows as i32 - 1 - y as i32;
    (MARGIN + x as i32 * CELL.0 + CELL.0 / 2, MARGIN + CAPTION + row_from_top * CELL.1 + CELL.1 / 2)
}

/// An arrow from `(sx, sy)` to `(ex, ey)` (along one axis), `width` wide.
fn arrow<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, (sx, sy): (i32, i32), (ex, ey): (i32, i32), width: u32, c: RGBColor) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw(&PathElement::new(vec![(sx, sy), (ex, ey)], c.stroke_width(width)))?;
    let (dx, dy) = ((ex - sx).signum(), (ey - sy).signum());
    let head = vec![(ex + dx * 8, ey + dy * 8), (ex - dy * 7, ey + dx * 7), (ex + dy * 7, ey - dx * 7)];
    area.draw(&Polygon::new(head, c.filled()))
}

/// What drawing on backend `DB` gives.
type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId], theme: Theme) -> Drawn<DB> {
    crate::text::register_font();
    let max = r.cores.iter().flat_map(|c| c.words_by_port.values().map(|w| w.words_out.max(w.words_in))).max().unwrap_or(0).max(1);
    let map = Heatmap { area, r, grid, theme, pal: theme.palette(), max };
    area.fill(&map.pal.ground)?;
    map.caption(title)?;
    map.colour_bar()?;
    map.key()?;
    for c in &r.cores {
        map.cell(c, relays.contains(&c.id))?;
    }
    map.arrows()
}

/// One chip's heatmap as it is drawn: the area, the report and its grid,
/// the look, and the scale of the arrows.
struct Heatmap<'a, DB: DrawingBackend> {
    area: &'a DrawingArea<DB, Shift>,
    r: &'a ChipReport,
    grid: Grid,
    theme: Theme,
    pal: Palette,
    /// The most words a port moved one way (at least 1): the widest arrow.
    max: u64,
}

impl<DB: DrawingBackend> Heatmap<'_, DB> {
    /// An arrow's width for `words`: 1 to 8 pixels.
    fn width(&self, words: u64) -> u32 {
        1 + (words as f64 / self.max as f64 * 7.0).round() as u32
    }

    /// The legends' font.
    fn legend(&self) -> TextStyle<'static> {
        ("sans-serif", 13).into_font().color(&self.pal.ink)
    }

    /// The caption: `title`, the steps and the share of maximum power, in
    /// a size that fits.
    fn caption(&self, title: &str) -> Drawn<DB> {
        let r = self.r;
        let caption = format!("{title}: {} steps, {:.1}% of max power ({:.1} mW)", group(r.steps), r.power_pct_of_max, r.power_mw);
        let pt = crate::text::caption_size(self.area, &caption, 2 * MARGIN)?;
        self.area.draw(&Text::new(caption, (MARGIN, 14), ("sans-serif", pt).into_font().color(&self.pal.ink)))
    }

    /// The colour bar at the top right, with ticks every 25 %.
    fn colour_bar(&self) -> Drawn<DB> {
        let (area, pal) = (self.area, &self.pal);
        let (w, _) = size(self.grid);
        let bar_x = w as i32 - MARGIN - 300;
        area.draw(&Text::new("active", (bar_x - 52, 48), self.legend()))?;
        for k in 0..50 {
            let x = bar_x + k * 5;
            area.draw(&Rectangle::new([(x, 46), (x + 5, 60)], self.theme.colour((k as f64 + 0.5) / 50.0).filled()))?;
        }
        area.draw(&Rectangle::new([(bar_x, 46), (bar_x + 250, 60)], pal.border.stroke_width(1)))?;
        for t in 0..=4 {
            let x = bar_x + t * 250 / 4;
            area.draw(&PathElement::new(vec![(x, 60), (x, 65)], pal.ink.stroke_width(1)))?;
            area.draw(&Text::new(format!("{}%", t * 25), (x - 10, 66), ("sans-serif", 11).into_font().color(&pal.ink)))?;
        }
        Ok(())
    }

    /// The key at the top left: two arrows with the words they stand for,
    /// and the relay outline.
    fn key(&self) -> Drawn<DB> {
        let (area, pal, max) = (self.area, &self.pal, self.max);
        area.draw(&Text::new("arrows: words written", (MARGIN, 44), self.legend()))?;
        arrow(area, (MARGIN + 160, 51), (MARGIN + 185, 51), self.width(max / 8), pal.arrow)?;
        // Spaces between thousands: at this size a comma reads as a decimal point.
        let spaced = |n: u64| group(n).replace(',', " ");
        area.draw(&Text::new(spaced(max / 8), (MARGIN + 198, 44), self.legend()))?;
        arrow(area, (MARGIN + 290, 51), (MARGIN + 315, 51), self.width(max), pal.arrow)?;
        area.draw(&Text::new(format!("{} words", spaced(max)), (MARGIN + 328, 44), self.legend()))?;
        area.draw(&Rectangle::new([(MARGIN + 470, 44), (MARGIN + 490, 58)], pal.relay.stroke_width(3)))?;
        area.draw(&Text::new("relay", (MARGIN + 496, 44), self.legend()))
    }

    /// Core `c`'s cell: coloured by its activity, outlined (more boldly for
    /// a relay), labelled with its id, role and activity.
    fn cell(&self, c: &CoreReport, is_relay: bool) -> Drawn<DB> {
        let (area, pal, theme) = (self.area, &self.pal, self.theme);
        let (cx, cy) = centre(self.grid, c.id);
        let (w, h) = (CELL.0 / 2 - 4, CELL.1 / 2 - 4);
        area.draw(&Rectangle::new([(cx - w, cy - h), (cx + w, cy + h)], theme.colour(c.activity).filled()))?;
        let border = if is_relay { pal.relay } else { pal.border };
        area.draw(&Rectangle::new([(cx - w, cy - h), (cx + w, cy + h)], border.stroke_width(if is_relay { 3 } else { 1 })))?;
        let text = ("sans-serif", 15).into_font().color(&theme.text_on(c.activity));
        // A copy of a placement on a board's chips names its roles
        // `chip/role`; the caption says the chip.
        let unprefixed = |x: String| match (&self.r.chip, x.split_once('/')) {
            (Some(_), Some((_, rest))) => rest.to_string(),
            _ => x,
        };
        let role = c.role.clone().map(|x| if is_relay { "relay".to_string() } else { unprefixed(x) }).unwrap_or_else(|| "-".into());
        area.draw(&Text::new(format!("{} {role}", c.id), (cx - w + 6, cy - h + 6), text.clone()))?;
        let pct = match c.activity * 100.0 {
            a if a > 0.0 && a < 0.05 => "<0.1%".to_string(),
            a => format!("{a:.1}%"),
        };
        area.draw(&Text::new(pct, (cx - w + 6, cy - h + 26), text))
    }

    /// Arrows: words each core wrote through each port, to the neighbour
    /// there, and words to and from the devices at the edge.
    fn arrows(&self) -> Drawn<DB> {
        for c in &self.r.cores {
            for (port, words) in &c.words_by_port {
                let Some(p) = s40_isa::Port::ALL.into_iter().find(|p| p.name() == port) else { continue };
                let side = self.grid.side_of(c.id, p);
                match self.grid.neighbour(c.id, side) {
                    Some(n) => self.link_arrow(c.id, n, side, words)?,
                    None => self.device_arrows(c.id, side, words)?,
                }
            }
        }
        Ok(())
    }

    /// The arrow for the words core `id` wrote to neighbour `n` on its
    /// `side`, if it wrote any.
    fn link_arrow(&self, id: CoreId, n: CoreId, side: Side, words: &PortWords) -> Drawn<DB> {
        if words.words_out == 0 {
            return Ok(());
        }
        let (ax, ay) = centre(self.grid, id);
        let (bx, by) = centre(self.grid, n);
        // Across the boundary between the two cells, below the labels; the
        // two directions of a link side by side.
        let (ox, oy) = match side {
            Side::East => (0, 16),
            Side::West => (0, 32),
            Side::North => (-12, 0),
            Side::South => (12, 0),
        };
        let (sx, sy) = (ax + (bx - ax) * 2 / 5 + ox, ay + (by - ay) * 2 / 5 + oy);
        let (ex, ey) = (ax + (bx - ax) * 3 / 5 + ox, ay + (by - ay) * 3 / 5 + oy);
        arrow(self.area, (sx, sy), (ex, ey), self.width(words.words_out), self.pal.arrow)
    }

    /// A device at core `id`'s outward `side`: an arrow across the margin
    /// each way words went, and its name (`SerDes` where no device is).
    fn device_arrows(&self, id: CoreId, side: Side, words: &PortWords) -> Drawn<DB> {
        let (ax, ay) = centre(self.grid, id);
        let (dx, dy) = match side {
            Side::East => (1, 0),
            Side::West => (-1, 0),
            Side::North => (0, -1),
            Side::South => (0, 1),
        };
        let inner = (ax + dx * (CELL.0 / 2 - 2), ay + dy * (CELL.1 / 2 - 2));
        let outer = (inner.0 + dx * (MARGIN - 14), inner.1 + dy * (MARGIN - 14));
        let mut name: Vec<&str> = self.r.devices.iter().filter(|d| d.core == id).map(|d| d.name.as_str()).collect();
        if name.is_empty() {
            // Words off the chip with no device there: a SerDes link.
            name.push("SerDes");
        }
        if words.words_in > 0 {
            arrow(self.area, outer, inner, self.width(words.words_in), self.pal.arrow)?;
        }
        if words.words_out > 0 {
            arrow(self.area, inner, outer, self.width(words.words_out), self.pal.arrow)?;
        }
        if words.words_in + words.words_out > 0 {
            let at = match side {
                Side::East | Side::West => (inner.0.min(outer.0), inner.1 + 12),
                _ => (inner.0 + 12, inner.1.min(outer.1)),
            };
            self.area.draw(&Text::new(name.join("/"), at, ("sans-serif", 11).into_font().color(&self.pal.ink)))?;
        }
        Ok(())
    }
}

/// A board's heatmaps, a chip's under the other: `chips` are the chips'
/// reports (cores numbered on their chip), `relays` each chip's relays.
pub fn board_png(chips: &[ChipReport], grid: Grid, title: &str, relays: &[Vec<CoreId>], theme: Theme) -> Result<Vec<u8>, String> {
    let (w, h) = size(grid);
    let h = h * chips.len() as u32;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_board(&root, chips, grid, title, relays, theme).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(encode_png(w, h, &rgb))
}

/// [`board_png`] as SVG text.
pub fn board_svg(chips: &[ChipReport], grid: Grid, title: &str, relays: &[Vec<CoreId>], theme: Theme) -> Result<String, String> {
    let (w, h) = size(grid);
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (w, h * chips.len() as u32)).into_drawing_area();
        draw_board(&root, chips, grid, title, relays, theme).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(s)
}

fn draw_board<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chips: &[ChipReport],
    grid: Grid,
    title: &str,
    relays: &[Vec<CoreId>],
    theme: Theme,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (k, area) in root.split_evenly((chips.len().max(1), 1)).iter().enumerate().take(chips.len()) {
        let r = &chips[k];
        let name = format!("{title}, chip {}", r.chip.as_deref().unwrap_or_default());
        draw(area, r, grid, &name, relays.get(k).map_or(&[][..], Vec::as_slice), theme)?;
    }
    Ok(())
}

/// The heatmap as PNG bytes.
pub fn png(r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId], theme: Theme) -> Result<Vec<u8>, String> {
    let (w, h) = size(grid);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, r, grid, title, relays, theme).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(encode_png(w, h, &rgb))
}

/// PNG encoding of an RGB buffer (the `image` crate; plotters' own encoder
/// writes only to files).
pub(crate) fn encode_png(w: u32, h: u32, rgb: &[u8]) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    if let Some(img) = image::RgbImage::from_raw(w, h, rgb.to_vec()) {
        let _ = img.write_to(&mut out, image::ImageFormat::Png);
    }
    out.into_inner()
}

/// The heatmap as SVG text.
pub fn svg(r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId], theme: Theme) -> Result<String, String> {
    let (w, h) = size(grid);
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
        draw(&root, r, grid, title, relays, theme).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(s)
}

/// The critical path to draw over a heatmap: the pairs of cores whose words
/// it crosses, and the cores it computes on, each with its share of the
/// path (0 to 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathOverlay {
    /// Pairs of neighbouring cores and the share of the path their words take.
    pub links: Vec<(CoreId, CoreId, f64)>,
    /// Cores and the share of the path they compute.
    pub cores: Vec<(CoreId, f64)>,
}

/// Yellow: the path over the heatmap's black-to-red cells.
const PATH: RGBColor = RGBColor(255, 215, 0);

fn draw_path<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId], theme: Theme, path: &PathOverlay) -> Drawn<DB> {
    draw(area, r, grid, title, relays, theme)?;
    // Widths scale with the share, the largest share drawn widest.
    let most_core = path.cores.iter().map(|c| c.1).fold(0.0, f64::max).max(1e-12);
    let most_link = path.links.iter().map(|l| l.2).fold(0.0, f64::max).max(1e-12);
    for &(id, share) in path.cores.iter().filter(|(_, s)| *s >= 0.005) {
        let (x, y) = centre(grid, id);
        let (hw, hh) = (CELL.0 / 2 - 4, CELL.1 / 2 - 4);
        let w = 1 + (share / most_core * 7.0).round() as u32;
        area.draw(&Rectangle::new([(x - hw, y - hh), (x + hw, y + hh)], PATH.stroke_width(w)))?;
    }
    for &(a, b, share) in path.links.iter().filter(|(_, _, s)| *s >= 0.001) {
        let w = 1 + (share / most_link * 9.0).round() as u32;
        area.draw(&PathElement::new(vec![centre(grid, a), centre(grid, b)], PATH.stroke_width(w)))?;
    }
    Ok(())
}

/// The heatmap with the critical path drawn over it (yellow: a frame on
/// each core it computes on and a line along each link it crosses, wider
/// for a larger share), as PNG bytes and SVG text.
pub fn with_path(r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId], theme: Theme, path: &PathOverlay) -> Result<(Vec<u8>, String), String> {
    let (w, h) = size(grid);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_path(&root, r, grid, title, relays, theme, path).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
        draw_path(&root, r, grid, title, relays, theme, path).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok((encode_png(w, h, &rgb), s))
}
