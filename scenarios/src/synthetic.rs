//! Synthetic stereo pairs made in code, with their true disparity.
//!
//! A scene is a list of fronto-parallel textured rectangles, each at one
//! disparity, painted back to front. The left view shows a surface at its own
//! coordinates, the right view shifted left by its disparity:
//! `R(x - d, y) = L(x, y)` wherever the surface is visible in both. Textures
//! are value noise from a local xorshift generator with a fixed seed, so the
//! same size always gives the same pixels.

use crate::gray::Gray;

/// One textured rectangle, in left-view coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Surface {
    /// Left, top, right (exclusive), bottom (exclusive).
    pub rect: (usize, usize, usize, usize),
    /// Disparity, pixels.
    pub disparity: u8,
    /// Texture seed.
    pub seed: u32,
}

/// A stereo pair and the left view's true disparity.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scene {
    /// Left view.
    pub left: Gray,
    /// Right view.
    pub right: Gray,
    /// True disparity of each left pixel.
    pub disparity: Gray,
}

fn xorshift(mut x: u32) -> u32 {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    x
}

/// Texture value of surface `seed` at (u, v): 4x4 blocks of noise, smoothed a little.
fn texture(seed: u32, u: usize, v: usize) -> u8 {
    let cell = |cu: usize, cv: usize| {
        let h = xorshift(seed.wrapping_mul(0x9E37_79B9) ^ (cu as u32).wrapping_mul(0x85EB_CA6B) ^ (cv as u32).wrapping_mul(0xC2B2_AE35) | 1);
        xorshift(h) % 200 + 28
    };
    let (cu, cv) = (u / 4, v / 4);
    ((cell(cu, cv) * 3 + cell(cu + 1, cv) + cell(cu, cv + 1) + cell(u / 3, v / 3)) / 6) as u8
}

/// Paint `surfaces` (back first) into a pair of `width` x `height` views.
pub fn render(width: usize, height: usize, surfaces: &[Surface]) -> Scene {
    let mut left = Gray::new(width, height);
    let mut right = Gray::new(width, height);
    let mut disparity = Gray::new(width, height);
    for s in surfaces {
        let (x0, y0, x1, y1) = s.rect;
        let d = s.disparity as usize;
        for y in y0..y1.min(height) {
            for x in x0..x1.min(width) {
                left.pixels[y * width + x] = texture(s.seed, x, y);
                disparity.pixels[y * width + x] = s.disparity;
            }
            for xr in x0.saturating_sub(d)..(x1 - d.min(x1)).min(width) {
                right.pixels[y * width + xr] = texture(s.seed, xr + d, y);
            }
        }
    }
    Scene { left, right, disparity }
}

/// The default scene: a textured background plane at disparity 2 and boxes at
/// disparities 5, 9, 12 and 15, sized to the image.
pub fn default_scene(width: usize, height: usize) -> Scene {
    let (w, h) = (width, height);
    let surfaces = [
        Surface { rect: (0, 0, w, h), disparity: 2, seed: 1 },
        Surface { rect: (w / 10, h / 8, w * 4 / 10, h / 2), disparity: 5, seed: 2 },
        Surface { rect: (w / 2, h / 5, w * 9 / 10, h * 3 / 5), disparity: 9, seed: 3 },
        Surface { rect: (w / 5, h * 3 / 5, w / 2, h * 9 / 10), disparity: 12, seed: 4 },
        Surface { rect: (w * 6 / 10, h * 7 / 10, w * 8 / 10, h * 19 / 20), disparity: 15, seed: 5 },
    ];
    render(width, height, &surfaces)
}


/// The named scenes, as scenarios give them (`input.synthetic.scene`).
pub const SCENES: [&str; 7] = ["clear", "left", "right", "centre", "bridge", "near", "deep"];

/// A named scene. The obstacle-avoidance scenes: a far textured plane
/// (disparity 3) and, but for `clear`, near boxes: `left`, `right` and
/// `centre` obstacles the full height at disparity 13; `bridge`, a span
/// across the top quarter of the view (ending two rows above the quarter,
/// so that the 3x3 window does not carry it into the next band), open on
/// the left; `near`, a box low in the left foreground at disparity 15 (like
/// the paper's recycle bin and leg). `deep`, for searches past 16
/// disparities: a plane at 3 and boxes at 10, 20, 28, 40 and 56 (32
/// disparities find all but the last two, 64 all). `None` for an unknown name.
pub fn named_scene(name: &str, width: usize, height: usize) -> Option<Scene> {
    let (w, h) = (width, height);
    let far = Surface { rect: (0, 0, w, h), disparity: 3, seed: 11 };
    let near = |rect, disparity, seed| Surface { rect, disparity, seed };
    let surfaces: Vec<Surface> = match name {
        "clear" => vec![far],
        "left" => vec![far, near((0, 0, w * 35 / 100, h), 13, 12)],
        "right" => vec![far, near((w * 65 / 100, 0, w, h), 13, 13)],
        "centre" => vec![far, near((w * 35 / 100, 0, w * 65 / 100, h), 13, 14)],
        "bridge" => vec![far, near((w / 4, 0, w, (h / 4).saturating_sub(2)), 13, 15)],
        "near" => vec![far, near((w * 5 / 100, h / 2, w * 30 / 100, h), 15, 16)],
        "deep" => vec![
            far,
            near((w / 10, h / 10, w * 3 / 10, h * 4 / 10), 10, 21),
            near((w * 4 / 10, h / 10, w * 6 / 10, h * 4 / 10), 20, 22),
            near((w * 7 / 10, h / 10, w * 9 / 10, h * 4 / 10), 28, 23),
            near((w * 2 / 10, h * 5 / 10, w * 45 / 100, h * 9 / 10), 40, 24),
            near((w * 6 / 10, h * 5 / 10, w * 9 / 10, h * 9 / 10), 56, 25),
        ],
        _ => return None,
    };
    Some(render(width, height, &surfaces))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_view_is_left_shifted_by_disparity() {
        let surfaces = [Surface { rect: (0, 0, 96, 32), disparity: 2, seed: 1 }, Surface { rect: (40, 8, 60, 24), disparity: 9, seed: 2 }];
        let s = render(96, 32, &surfaces);
        for y in 0..32 {
            for x in 2..96 {
                let in_box = (8..24).contains(&y) && (40..60).contains(&x);
                // Background pixels whose right-view spot the box does not cover.
                let covered = (8..24).contains(&y) && (40 - 9..60 - 9).contains(&(x - 2));
                if in_box {
                    assert_eq!(s.right.at(x - 9, y), s.left.at(x, y), "box ({x},{y})");
                    assert_eq!(s.disparity.at(x, y), 9);
                } else if !covered {
                    assert_eq!(s.right.at(x - 2, y), s.left.at(x, y), "background ({x},{y})");
                    assert_eq!(s.disparity.at(x, y), 2);
                }
            }
        }
        assert_eq!(default_scene(96, 64), default_scene(96, 64), "deterministic");
    }
}
