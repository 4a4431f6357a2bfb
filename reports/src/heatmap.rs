//! The activity heatmap, like the paper's Figures 6 and 9: each core a cell
//! coloured from black (0 % active) to red (100 %, never asleep), labelled
//! with its role and activity; relays marked; arrows between neighbours as
//! wide as the words they moved; the steps and the share of maximum power in
//! the caption.

use plotters::coord::Shift;
use plotters::prelude::*;
use crate::group;
use s40_engine::{ChipReport, CoreId, Grid, Side};

/// Cell size in pixels.
const CELL: (i32, i32) = (150, 100);
const MARGIN: i32 = 30;
const CAPTION: i32 = 50;

/// Image size for `grid`.
pub fn size(grid: Grid) -> (u32, u32) {
    (
        (grid.columns as i32 * CELL.0 + 2 * MARGIN) as u32,
        (grid.rows as i32 * CELL.1 + 2 * MARGIN + CAPTION) as u32,
    )
}

/// The colour of a cell `activity` (0..1) active: black to red.
pub fn colour(activity: f64) -> RGBColor {
    RGBColor((activity.clamp(0.0, 1.0) * 255.0).round() as u8, 0, 0)
}

/// The pixel at the centre of a core's cell (row 0 at the bottom, as on the chip).
pub fn centre(grid: Grid, id: CoreId) -> (i32, i32) {
    let (x, y) = grid.pos(id);
    let row_from_top = grid.rows as i32 - 1 - y as i32;
    (MARGIN + x as i32 * CELL.0 + CELL.0 / 2, MARGIN + CAPTION + row_from_top * CELL.1 + CELL.1 / 2)
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId]) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    crate::text::register_font();
    area.fill(&RGBColor(40, 40, 48))?;
    let caption = format!(
        "{title}: {} steps, {:.1}% of max power ({:.1} mW)",
        group(r.steps),
        r.power_pct_of_max,
        r.power_mw
    );
    let pt = crate::text::caption_size(area, &caption, 2 * MARGIN)?;
    area.draw(&Text::new(caption, (MARGIN, 14), ("sans-serif", pt).into_font().color(&WHITE)))?;
    // Legend: activity from black to red, arrows by words moved.
    let (w, _) = size(grid);
    let lx = w as i32 - MARGIN - 220;
    let legend = ("sans-serif", 13).into_font().color(&WHITE);
    area.draw(&Text::new("active 0%", (lx - 70, 50), legend.clone()))?;
    for k in 0..10 {
        let x = lx + k * 14;
        area.draw(&Rectangle::new([(x, 48), (x + 14, 62)], colour(k as f64 / 9.0).filled()))?;
    }
    area.draw(&Text::new("100%", (lx + 146, 50), legend.clone()))?;
    area.draw(&Text::new("arrows: words moved", (MARGIN, 50), legend))?;
    for c in &r.cores {
        let (cx, cy) = centre(grid, c.id);
        let (w, h) = (CELL.0 / 2 - 4, CELL.1 / 2 - 4);
        area.draw(&Rectangle::new([(cx - w, cy - h), (cx + w, cy + h)], colour(c.activity).filled()))?;
        let is_relay = relays.contains(&c.id);
        let border = if is_relay { RGBColor(80, 160, 255) } else { RGBColor(90, 90, 100) };
        area.draw(&Rectangle::new([(cx - w, cy - h), (cx + w, cy + h)], border.stroke_width(if is_relay { 3 } else { 1 })))?;
        let text = ("sans-serif", 15).into_font().color(&WHITE);
        let role = c.role.clone().map(|r| if is_relay { "relay".to_string() } else { r }).unwrap_or_else(|| "-".into());
        area.draw(&Text::new(format!("{} {role}", c.id), (cx - w + 6, cy - h + 6), text.clone()))?;
        area.draw(&Text::new(format!("{:.1}%", c.activity * 100.0), (cx - w + 6, cy - h + 26), text))?;
    }
    // Arrows: words each core wrote through each port, to the neighbour there.
    let max = r.cores.iter().flat_map(|c| c.words_by_port.values().map(|w| w.words_out)).max().unwrap_or(0).max(1);
    for c in &r.cores {
        for (port, words) in &c.words_by_port {
            if words.words_out == 0 {
                continue;
            }
            let Some(p) = s40_isa::Port::ALL.into_iter().find(|p| p.name() == port) else { continue };
            let side = grid.side_of(c.id, p);
            let Some(n) = grid.neighbour(c.id, side) else { continue };
            let (ax, ay) = centre(grid, c.id);
            let (bx, by) = centre(grid, n);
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
            let width = 1 + (words.words_out as f64 / max as f64 * 7.0).round() as u32;
            let style = RGBColor(255, 210, 60).stroke_width(width);
            area.draw(&PathElement::new(vec![(sx, sy), (ex, ey)], style))?;
            let (dx, dy) = ((ex - sx).signum(), (ey - sy).signum());
            let head = vec![(ex + dx * 8, ey + dy * 8), (ex - dy * 7, ey + dx * 7), (ex + dy * 7, ey - dx * 7)];
            area.draw(&Polygon::new(head, RGBColor(255, 210, 60).filled()))?;
        }
    }
    Ok(())
}

/// The heatmap as PNG bytes.
pub fn png(r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId]) -> Result<Vec<u8>, String> {
    let (w, h) = size(grid);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, r, grid, title, relays).map_err(|e| e.to_string())?;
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
pub fn svg(r: &ChipReport, grid: Grid, title: &str, relays: &[CoreId]) -> Result<String, String> {
    let (w, h) = size(grid);
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
        draw(&root, r, grid, title, relays).map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(s)
}
