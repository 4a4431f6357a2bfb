//! The bundled font and captions that fit: what the heatmap and the plots
//! share about text.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Make the bundled DejaVu Sans the `sans-serif` font (once).
pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../fonts/DejaVuSans.ttf"));
    });
}

/// The caption font size, 20 points or less: a long scenario name shrinks
/// the caption until it fits the area's width less `margin` pixels.
pub(crate) fn caption_size<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, margin: i32) -> Result<f64, DrawingAreaErrorKind<DB::ErrorType>> {
    let room = area.dim_in_pixel().0 as i32 - margin;
    let mut pt = 20.0;
    while pt > 11.0 && area.estimate_text_size(text, &("sans-serif", pt).into_font().into_text_style(area))?.0 as i32 > room {
        pt -= 1.0;
    }
    Ok(pt)
}

#[cfg(test)]
mod tests {
    use super::caption_size;
    use plotters::prelude::*;

    /// A short caption keeps 20 points; a long one shrinks until it fits.
    #[test]
    fn captions_shrink_to_fit() {
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (600, 100)).into_drawing_area();
        super::register_font();
        assert_eq!(caption_size(&root, "short", 60).unwrap(), 20.0);
        let long = "a scenario name long enough to run past the right edge of a 600 pixel image";
        let pt = caption_size(&root, long, 60).unwrap();
        assert!(pt < 20.0, "{pt}");
        let (w, _) = root.estimate_text_size(long, &("sans-serif", pt).into_font().into_text_style(&root)).unwrap();
        assert!(w <= 540, "{w} px at {pt} pt");
    }
}
