//! Pixels a scene cannot hold: a negative or NaN sample (a lossy codec's ringing around a bright source, noise
//! around black, a colour outside the working space's gamut, a damaged file), repaired so that the model sees a
//! plausible colour instead of a black or saturated speck.
//!
//! The policy, on working-space (linear Rec. 709) RGB:
//! 1. A pixel with a negative channel whose luminance `Y` is still positive keeps its luminance and its hue: it is
//!    desaturated towards the grey of the same `Y` just enough that its lowest channel is 0
//!    (`p' = Y + s (p - Y)`, `s = Y / (Y - min p)`). This is the usual gamut clip at constant luminance.
//! 2. A pixel whose luminance is not positive while a channel is negative, or that holds a NaN, says nothing
//!    usable about the scene: it becomes the mean of its valid 8-neighbours, grown outwards one ring at a time (at
//!    most [`MAX_FILL_RINGS`] rings, enough for the rings a codec leaves around a light source); a pixel with no
//!    valid pixel within that distance becomes black.
//! 3. A dropout inside a light source: a pixel whose luminance lies more than four decades ([`DROPOUT_DEPTH`])
//!    below each of its eight neighbours', the least of which is within three decades ([`SOURCE_DEPTH`]) of the
//!    frame's brightest pixel, becomes the mean of those neighbours. No optical image holds one (a lens spreads a
//!    source's light over its neighbours); a lossy codec (DWAA/DWAB's quantised blocks) can leave one inside a sun,
//!    which the local model would adapt to itself and show as a grey speck. Dark pixels in dark regions (the exact
//!    zeros of renders) are not inside a source and are kept; pixels on the frame's border are not tested.
//!
//! Other pixels are never changed.

use crate::PIXELS_PER_TASK;
use eyeadapt_model::colour::photopic as luminance;
use rayon::prelude::*;

/// How many rings of neighbours a hole is filled from before its pixels become black.
pub const MAX_FILL_RINGS: usize = 16;

/// A dropout's luminance is below this share of each of its eight neighbours' (step 3: four decades).
pub const DROPOUT_DEPTH: f32 = 1e-4;

/// ... and the least of those neighbours is at least this share of the frame's brightest pixel's luminance (step 3:
/// inside a light source, within three decades of the brightest).
pub const SOURCE_DEPTH: f32 = 1e-3;

/// What [`repair`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Repaired {
    /// Pixels desaturated at constant luminance (a negative channel, positive luminance).
    pub desaturated: usize,
    /// Pixels filled from their neighbours (no usable luminance).
    pub filled: usize,
    /// Pixels left black: no valid pixel within [`MAX_FILL_RINGS`].
    pub blackened: usize,
    /// Dropouts inside a light source, filled from their neighbours (step 3).
    pub dropouts: usize,
}

/// Whether a pixel needs repair: a negative or NaN channel.
fn needs_repair(p: [f32; 3]) -> bool {
    p.iter().any(|c| c.is_nan() || *c < 0.0)
}

/// Step 1 at one pixel: `Some(p')` at constant luminance, or `None` where the pixel must be filled.
#[allow(clippy::manual_clamp)] // `clamp` would keep a NaN (0 × ∞ next to ±f32::MAX), which `max` turns into 0
fn desaturate(p: [f32; 3]) -> Option<[f32; 3]> {
    let y = luminance(p);
    if !(y > 0.0 && y.is_finite()) {
        return None;
    }
    let low = p[0].min(p[1]).min(p[2]);
    let s = y / (y - low);
    // The exact result lies between 0 and the largest channel; near f32::MAX its f32 rounding can overflow.
    Some(p.map(|c| (y + s * (c - y)).max(0.0).min(f32::MAX)))
}

/// Repair `pixels` (`width` × `height`, working-space RGB) in place by the policy of this module.
pub fn repair(pixels: &mut [[f32; 3]], width: usize) -> Repaired {
    if width == 0 {
        return Repaired::default();
    }
    // Step 1 over the whole frame, in parallel; the pixels left to fill are collected (rare: a few per million).
    let (desaturated, holes) = pixels
        .par_chunks_mut(PIXELS_PER_TASK)
        .enumerate()
        .map(|(chunk, run)| {
            let (mut desaturated, mut left) = (0, Vec::new());
            for (i, p) in run.iter_mut().enumerate() {
                if needs_repair(*p) {
                    match desaturate(*p) {
                        Some(q) => {
                            *p = q;
                            desaturated += 1;
                        }
                        None => left.push(chunk * PIXELS_PER_TASK + i),
                    }
                }
            }
            (desaturated, left)
        })
        .reduce(
            || (0, Vec::new()),
            |(n, mut a), (m, b)| {
                a.extend(b);
                (n + m, a)
            },
        );
    let holes_found = holes.len();
    let blackened = fill(pixels, width, holes);
    let dropouts = fill_dropouts(pixels, width);
    Repaired { desaturated, filled: holes_found - blackened, blackened, dropouts }
}

/// Step 3: fill the dropouts inside light sources from their eight neighbours; returns how many. The pixels are
/// valid here (steps 1-2): finite and not negative.
fn fill_dropouts(pixels: &mut [[f32; 3]], width: usize) -> usize {
    let height = pixels.len() / width;
    if width < 3 || height < 3 {
        return 0;
    }
    let brightest = pixels.par_iter().map(|&p| luminance(p)).reduce(|| 0.0, f32::max);
    let source = brightest * SOURCE_DEPTH;
    if !(source > 0.0 && source.is_finite()) {
        return 0;
    }
    let frame: &[[f32; 3]] = pixels;
    let found: Vec<(usize, [f32; 3])> = (1..height - 1)
        .into_par_iter()
        .flat_map_iter(|row| {
            let mut found = Vec::new();
            // Each pixel's luminance once, carried to the next as its left neighbour's.
            let mut left = luminance(frame[row * width]);
            for x in 1..width - 1 {
                let i = row * width + x;
                let y = luminance(frame[i]);
                // Nearly every pixel stops here: its left neighbour is no source, or the pixel is not far below it.
                if left >= source && y < DROPOUT_DEPTH * left {
                    let (mut least, mut sum) = (f32::MAX, [0.0f64; 3]);
                    for j in
                        [i - width - 1, i - width, i - width + 1, i - 1, i + 1, i + width - 1, i + width, i + width + 1]
                    {
                        least = least.min(luminance(frame[j]));
                        (0..3).for_each(|c| sum[c] += f64::from(frame[j][c]));
                    }
                    if least >= source && y < DROPOUT_DEPTH * least {
                        found.push((i, sum.map(|s| (s / 8.0) as f32)));
                    }
                }
                left = y;
            }
            found
        })
        .collect();
    for &(i, p) in &found {
        pixels[i] = p;
    }
    found.len()
}

/// Step 2: fill `holes` ring by ring from their valid 8-neighbours; returns how many were left black.
fn fill(pixels: &mut [[f32; 3]], width: usize, mut holes: Vec<usize>) -> usize {
    let height = pixels.len() / width;
    let mut invalid = vec![false; pixels.len()];
    holes.iter().for_each(|&i| invalid[i] = true);
    for _ in 0..MAX_FILL_RINGS {
        if holes.is_empty() {
            break;
        }
        // Each ring is filled from the pixels valid before it, so the result does not depend on the order.
        let filled: Vec<(usize, Option<[f32; 3]>)> = holes
            .iter()
            .map(|&i| {
                let (x, y) = (i % width, i / width);
                let (mut sum, mut n) = ([0.0f64; 3], 0u32);
                for ny in y.saturating_sub(1)..=(y + 1).min(height - 1) {
                    for nx in x.saturating_sub(1)..=(x + 1).min(width - 1) {
                        let j = ny * width + nx;
                        if !invalid[j] {
                            (0..3).for_each(|c| sum[c] += f64::from(pixels[j][c]));
                            n += 1;
                        }
                    }
                }
                (i, (n > 0).then(|| sum.map(|s| (s / f64::from(n)) as f32)))
            })
            .collect();
        holes.clear();
        for (i, value) in filled {
            match value {
                Some(p) => {
                    pixels[i] = p;
                    invalid[i] = false;
                }
                None => holes.push(i),
            }
        }
    }
    for &i in &holes {
        pixels[i] = [0.0; 3];
    }
    holes.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_negative_channel_is_desaturated_at_constant_luminance_and_hue() {
        // Orange-ish with a negative blue, as a lossy codec leaves next to a lamp.
        let p = [3.0f32, 1.0, -0.5];
        let y = luminance(p);
        let mut pixels = vec![p];
        let r = repair(&mut pixels, 1);
        let q = pixels[0];
        assert_eq!(r, Repaired { desaturated: 1, filled: 0, blackened: 0, dropouts: 0 });
        assert!((luminance(q) - y).abs() < 1e-5 * y, "luminance kept: {} vs {y}", luminance(q));
        assert!(q[2].abs() < 1e-6, "the lowest channel is 0: {q:?}");
        // Hue kept: the pixel lies on the line from the grey of its luminance through the original colour.
        let (d, e) = (p.map(|c| c - y), q.map(|c| c - y));
        let s = e[0] / d[0];
        assert!((0.0..1.0).contains(&s) && (0..3).all(|c| (e[c] - s * d[c]).abs() < 1e-5), "{d:?} {e:?}");
    }

    #[test]
    fn desaturation_next_to_the_largest_float_stays_finite() {
        // fuzz/read: the sum y + s (c - y) rounded past f32::MAX for this pixel of a float TIFF.
        let mut pixels = vec![[f32::MAX, -0.25, f32::from_bits(0x7f77_faa7)], [f32::MAX, f32::MAX, -f32::MAX]];
        assert_eq!(repair(&mut pixels, 2).desaturated, 2);
        assert_eq!(pixels[0][0], f32::MAX);
        // Here y - min p overflows: s = 0 and 0 × -∞ for the lowest channel.
        assert_eq!(pixels[1][2], 0.0);
        assert!(pixels.iter().flatten().all(|c| c.is_finite() && *c >= 0.0), "{pixels:?}");
    }

    #[test]
    fn pixels_without_negative_samples_are_not_touched() {
        let mut pixels = vec![[0.0f32, 0.0, 0.0], [1e-9, 0.0, 5.0], [-0.0, 2.0, 1.0]];
        let before = pixels.clone();
        assert_eq!(repair(&mut pixels, 3), Repaired::default());
        assert_eq!(pixels, before);
    }

    #[test]
    fn a_ring_around_a_light_source_is_filled_from_the_glow() {
        // A glow of 1000 with a bright centre, and a ring of pixels with no usable luminance around the centre, two
        // pixels wide: each is filled from the glow, never black.
        let (w, h) = (21, 21);
        let mut pixels = vec![[1000.0f32; 3]; w * h];
        pixels[10 * w + 10] = [1e6; 3];
        for y in 7..14 {
            for x in 7..14 {
                let r = (x as i32 - 10).abs().max((y as i32 - 10).abs());
                if (1..=2).contains(&r) {
                    pixels[y * w + x] = [-50.0, -20.0, f32::NAN];
                }
            }
        }
        let r = repair(&mut pixels, w);
        assert_eq!((r.filled, r.blackened), (24, 0));
        assert!(pixels.iter().all(|p| p.iter().all(|c| *c >= 1000.0)), "no pixel of the ring darker than the glow");
    }

    #[test]
    fn a_dropout_inside_a_source_is_filled_and_a_dark_pixel_in_the_dark_is_kept() {
        // A 10⁶ sun of 5x5 in a sky of 100; inside it a pixel of luminance 0.29, more than four decades below each
        // neighbour (the least of them, 2·10⁴, is a shaded pixel beside it, itself under two decades below the sun
        // and kept); an exact zero in the sky, which is no source, is kept too.
        let (w, h) = (16, 12);
        let mut pixels = vec![[100.0f32; 3]; w * h];
        for y in 3..8 {
            for x in 4..9 {
                pixels[y * w + x] = [1e6; 3];
            }
        }
        let (speck, shade, zero) = (5 * w + 6, 4 * w + 5, 10 * w + 12);
        pixels[speck] = [0.5, 0.25, 0.1];
        pixels[shade] = [2e4; 3];
        pixels[zero] = [0.0; 3];
        let r = repair(&mut pixels, w);
        assert_eq!(r.dropouts, 1);
        // The speck's neighbours: seven pixels of the sun and the shaded one.
        let mean = (7.0 * 1e6 + 2e4) / 8.0;
        assert!(pixels[speck].iter().all(|c| (c / mean - 1.0).abs() < 1e-6), "{:?}", pixels[speck]);
        assert_eq!((pixels[shade], pixels[zero]), ([2e4; 3], [0.0; 3]));
    }

    #[test]
    fn a_hole_far_from_any_valid_pixel_becomes_black() {
        let w = 2 * MAX_FILL_RINGS + 3;
        let mut pixels = vec![[-1.0f32; 3]; w * w];
        pixels[0] = [4.0; 3];
        let r = repair(&mut pixels, w);
        assert!(r.blackened > 0 && r.filled > 0 && r.filled + r.blackened == w * w - 1);
        assert_eq!(pixels[w * w - 1], [0.0; 3], "the far corner is black");
        assert_eq!(pixels[1], [4.0; 3], "the next pixel is its only valid neighbour's colour");
    }
}
