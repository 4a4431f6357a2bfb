//! The chip's stereo computation in plain Rust, bit for bit.
//!
//! The chip sees each image as one stream of 3-pixel columns in raster
//! order: column c = y·W + x holds the pixels of rows y−2, y−1 and y at x,
//! with rows above the image reading as 0 (the row rings start zeroed). PE j
//! pairs the left column c with the right column c − j (0 before the first
//! column) and keeps the last three column sums, so for stream step c the
//! chip outputs
//!
//! ```text
//!   d(c) = argmin_j  CS_j(c−2) + CS_j(c−1) + CS_j(c)     (sums modulo 2^18)
//!   CS_j(c) = Σ_rows cost(L_c[row], R_{c−j}[row]),   CS_j(c) = 0 for c < 0
//!   cost = |L − R| (SAD)   or   (L − R)² / 2 rounded down (SSD, paper eq. 4)
//! ```
//!
//! scanning j = 0..D−1 (D = 16 on one chip; a PE chain continued over
//! SerDes onto more chips has more) with a running best that starts at 0x1FFFF and is
//! replaced only when the sign bit of (value − best) mod 2^18 is set: the
//! smallest disparity wins ties. An SSD window sum can reach 292,608, over
//! 2^18; it wraps, and the comparison of wrapped values is what the chip
//! does, so the reference does the same.
//!
//! Step c is the window centred at column c − 1 of row y − 1, so the depth
//! map pixel (x, y) is output c = (y + 1)·W + x + 1. At the left edge the
//! window and the disparity search run on into the end of the row before
//! (the chip streams rows back to back); the first row's window has a zero
//! row above it. The last image row and pixel (W−1, H−2) get no output and
//! are 0 in the depth map.

use crate::gray::Gray;

/// The matching cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Cost {
    /// Sum of absolute differences.
    Sad,
    /// Sum of squared differences, each halved.
    Ssd,
}

impl Cost {
    /// The `sq` constant the PE program takes.
    pub fn pe_constant(self) -> i64 {
        match self {
            Cost::Sad => 0,
            Cost::Ssd => 1,
        }
    }

    /// Name as printed.
    pub fn name(self) -> &'static str {
        match self {
            Cost::Sad => "SAD",
            Cost::Ssd => "SSD",
        }
    }

    fn of(self, l: u8, r: u8) -> u32 {
        let d = (l as i32 - r as i32).unsigned_abs();
        match self {
            Cost::Sad => d,
            Cost::Ssd => d * d / 2,
        }
    }
}

/// Number of disparities (PEs) of one chip's chain.
pub const DISPARITIES: usize = 16;
const MASK: u32 = (1 << 18) - 1;

/// The column of stream step `c` (rows y−2, y−1, y), zeros before the stream.
fn column(img: &Gray, c: isize) -> [u8; 3] {
    if c < 0 {
        return [0; 3];
    }
    let (y, x) = (c as usize / img.width, c as usize % img.width);
    let px = |row: isize| if row < 0 { 0 } else { img.at(x, row as usize) };
    [px(y as isize - 2), px(y as isize - 1), px(y as isize)]
}

/// The chip's output stream: one disparity per input pixel, in order, over
/// `disparities` disparities.
pub fn stream(left: &Gray, right: &Gray, cost: Cost, disparities: usize) -> Vec<u8> {
    let n = left.width * left.height;
    let col_sum = |c: isize, j: usize| -> u32 {
        if c < 0 {
            return 0;
        }
        let l = column(left, c);
        let r = column(right, c - j as isize);
        (0..3).map(|i| cost.of(l[i], r[i])).sum::<u32>() & MASK
    };
    let mut out = Vec::with_capacity(n);
    for c in 0..n as isize {
        let mut best = 0x1FFFFu32;
        let mut idx = 0u8;
        for j in 0..disparities {
            let v = (col_sum(c - 2, j) + col_sum(c - 1, j) + col_sum(c, j)) & MASK;
            if (v.wrapping_sub(best) & MASK) & (1 << 17) != 0 {
                best = v;
                idx = j as u8;
            }
        }
        out.push(idx);
    }
    out
}

/// The depth map (disparities, not scaled) from an output stream.
pub fn depth(stream: &[u8], width: usize, height: usize) -> Gray {
    let mut d = Gray::new(width, height);
    for y in 0..height {
        for x in 0..width {
            let c = (y + 1) * width + x + 1;
            if let Some(&v) = stream.get(c) {
                d.pixels[y * width + x] = v;
            }
        }
    }
    d
}

/// Bad-pixel rate: share of pixels with known truth (`truth` > 0, scaled by
/// `scale`) and, if given, `mask` > 0, where |d − truth/scale| > 1.
pub fn bad_pixels(depth: &Gray, truth: &Gray, scale: u8, mask: Option<&Gray>) -> (usize, usize) {
    bad_pixels_where(depth, truth, scale, mask, |_, _| true)
}

/// [`bad_pixels`] over the pixels (x, y) that `counted` takes.
pub fn bad_pixels_where(depth: &Gray, truth: &Gray, scale: u8, mask: Option<&Gray>, counted: impl Fn(usize, usize) -> bool) -> (usize, usize) {
    let mut bad = 0;
    let mut n = 0;
    let w = depth.width.max(1);
    for i in 0..depth.pixels.len() {
        let t = truth.pixels[i];
        if t == 0 || mask.is_some_and(|m| m.pixels[i] == 0) || !counted(i % w, i / w) {
            continue;
        }
        n += 1;
        let diff = (depth.pixels[i] as i32 * scale as i32 - t as i32).abs();
        if diff > scale as i32 {
            bad += 1;
        }
    }
    (bad, n)
}


/// Stripes of the obstacle-avoidance step.
pub const STRIPES: usize = 12;

/// The stripes a stream column counts into, as Ob Avoid's segments give them:
/// stripe k covers columns 31k .. 31k+46, the last one 341 .. W-1.
pub fn stripes_of(col: usize) -> impl Iterator<Item = usize> {
    let (k, r) = (col / 31, col % 31);
    let main = k.min(STRIPES - 1);
    let overlap = (col < 372 && k >= 1 && r < 16).then(|| k - 1);
    std::iter::once(main).chain(overlap)
}

/// Ob Avoid and Min Stripe on the depth stream, exactly as the chip: white
/// flags (disparity ≥ `near`) counted per stripe over 4 bands of H/4 stream
/// rows (stream word j of a row counts as column j), then the winner: the
/// smallest total, scanning stripes 6..12 then 1..5 (0-based 5..11, 0..4)
/// with a strictly-smaller test. Returns the 48 tile counts (band by band)
/// and the winner (0-based), or just the winner.
pub fn obstacle_values(stream: &[u8], width: usize, height: usize, near: u8, tiles: bool) -> Vec<u32> {
    let band_rows = height / 4;
    let mut bands = vec![[0u32; STRIPES]; 4];
    for (c, &d) in stream.iter().enumerate().take(4 * band_rows * width) {
        if d >= near {
            for k in stripes_of(c % width) {
                bands[c / width / band_rows][k] += 1;
            }
        }
    }
    let mut out: Vec<u32> = if tiles { bands.iter().flatten().copied().collect() } else { vec![] };
    out.push(winner(&bands) as u32);
    out
}

/// The winner stripe (0-based) over the totals of `bands`, with the chip's
/// scan order and tie rule.
pub fn winner(bands: &[[u32; STRIPES]]) -> usize {
    let totals: Vec<u32> = (0..STRIPES).map(|k| bands.iter().map(|b| b[k]).sum()).collect();
    let mut best = 0x1FFFF;
    let mut idx = 0;
    for k in (5..STRIPES).chain(0..5) {
        if totals[k] < best {
            best = totals[k];
            idx = k;
        }
    }
    idx
}

/// Heading for a winner stripe (0-based), as a fraction of the field of view:
/// the stripe's centre column less the image centre, over the width;
/// negative is left.
pub fn heading(stripe: usize, width: usize) -> f64 {
    let lo = 31 * stripe;
    let hi = if stripe + 1 == STRIPES { width } else { (lo + 47).min(width) };
    ((lo + hi) as f64 / 2.0 - width as f64 / 2.0) / width as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_shift_is_found() {
        let s = crate::synthetic::render(64, 16, &[crate::synthetic::Surface { rect: (0, 0, 64, 16), disparity: 6, seed: 9 }]);
        let d = depth(&stream(&s.left, &s.right, Cost::Sad, DISPARITIES), 64, 16);
        for y in 2..14 {
            for x in 20..60 {
                assert_eq!(d.at(x, y), 6, "({x},{y})");
            }
        }
    }
}
