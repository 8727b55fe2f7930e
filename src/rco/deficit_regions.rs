//! Finding deficit regions in the pixels of a painted frame, without the deficit configuration:
//! the image is cut into 4×4 blocks; a block is *blank* when at least 12 of its pixels are pure
//! black (rendered surfaces always carry some ambient light) and *noisy* when at least 9 of its
//! pixels differ sharply from both their right and lower neighbours in every sense (rendered
//! edges are sharp in one direction, painted noise in all) and its pixels take many colours
//! (painted noise is random in each channel; a rendered pattern that aliases into a pixel
//! checkerboard, like a lane marking seen at a grazing angle, alternates between two or three
//! surface colours); 8-connected blocks of a kind form a
//! region, boxes refined to the pixel for blank regions. Regions smaller than `min_blocks`
//! blocks are dropped.
//!
//! Blurred fills are looked for only with `blur` on (off by default): a block is *blurred* when
//! its pixels ramp — a moderate gradient (`blur_gradient`, mean grey levels per pixel) with
//! almost no curvature (`blur_sharpness`: the mean Laplacian over the mean gradient) — which a
//! box blur of a detailed scene leaves and the flat-shaded surfaces and sharp edges of a render
//! do not. The measured false-alarm rate on clean frames (docs/llm-rco.md) is why it is off.

use serde::{Deserialize, Serialize};

use crate::deficit::PixelBox;

/// Detector settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegionDetector {
    /// Smallest region kept (blocks of 4×4 px).
    pub min_blocks: usize,
    /// Per-pixel sum of absolute channel differences that counts as a noise edge.
    pub noise_edge: u32,
    /// Fewest distinct colours (at 3 bits per channel) among a noisy block's 16 pixels.
    pub noise_colours: usize,
    /// Look for blurred fills too.
    pub blur: bool,
    /// The range of a blurred block's mean gradient (grey levels per pixel).
    pub blur_gradient: [f64; 2],
    /// The largest mean Laplacian of a blurred block, as a share of its mean gradient.
    pub blur_sharpness: f64,
}

impl Default for RegionDetector {
    fn default() -> Self {
        Self {
            min_blocks: 2,
            noise_edge: 150,
            noise_colours: 8,
            blur: false,
            blur_gradient: [1.5, 12.0],
            blur_sharpness: 0.6,
        }
    }
}

const BLOCK: usize = 4;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Clean,
    Blank,
    Noisy,
    Blurred,
}

impl RegionDetector {
    /// The deficit regions of an RGB image `width`×`height`.
    pub fn regions(&self, rgb: &[u8], width: u32, height: u32) -> Vec<PixelBox> {
        let (w, h) = (width as usize, height as usize);
        if rgb.len() < w * h * 3 || w < BLOCK || h < BLOCK {
            return vec![];
        }
        let (bw, bh) = (w / BLOCK, h / BLOCK);
        let px = |x: usize, y: usize| {
            let i = (y * w + x) * 3;
            [rgb[i], rgb[i + 1], rgb[i + 2]]
        };
        let diff = |a: [u8; 3], b: [u8; 3]| {
            a.iter()
                .zip(b)
                .map(|(&p, q)| u32::from(p.abs_diff(q)))
                .sum::<u32>()
        };
        let mut kinds = vec![Kind::Clean; bw * bh];
        for by in 0..bh {
            for bx in 0..bw {
                let (mut black, mut rough, mut seen) = (0, 0, 0);
                let mut colours = [0u16; BLOCK * BLOCK];
                let mut distinct = 0;
                // Stop as soon as neither kind can reach its count (most blocks are clean).
                'block: for y in by * BLOCK..(by + 1) * BLOCK {
                    for x in bx * BLOCK..(bx + 1) * BLOCK {
                        let p = px(x, y);
                        if p == [0, 0, 0] {
                            black += 1;
                        }
                        let coarse = (u16::from(p[0] >> 5) << 6)
                            | (u16::from(p[1] >> 5) << 3)
                            | u16::from(p[2] >> 5);
                        if !colours[..distinct].contains(&coarse) {
                            colours[distinct] = coarse;
                            distinct += 1;
                        }
                        if x + 1 < w
                            && y + 1 < h
                            && diff(p, px(x + 1, y)) > self.noise_edge
                            && diff(p, px(x, y + 1)) > self.noise_edge
                        {
                            rough += 1;
                        }
                        seen += 1;
                        let left = BLOCK * BLOCK - seen;
                        if black + left < 12 && rough + left < 9 {
                            break 'block;
                        }
                    }
                }
                kinds[by * bw + bx] = if black >= 12 {
                    Kind::Blank
                } else if rough >= 9 && distinct >= self.noise_colours {
                    Kind::Noisy
                } else if self.blur && self.ramps(rgb, w, h, bx, by) {
                    Kind::Blurred
                } else {
                    Kind::Clean
                };
            }
        }
        let mut seen = vec![false; bw * bh];
        let mut out = Vec::new();
        let mut stack = Vec::new();
        for start in 0..bw * bh {
            let kind = kinds[start];
            if kind == Kind::Clean || seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let (mut x0, mut y0, mut x1, mut y1, mut n) = (usize::MAX, usize::MAX, 0, 0, 0);
            while let Some(b) = stack.pop() {
                let (bx, by) = (b % bw, b / bw);
                n += 1;
                x0 = x0.min(bx);
                y0 = y0.min(by);
                x1 = x1.max(bx + 1);
                y1 = y1.max(by + 1);
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (bx as i64 + dx, by as i64 + dy);
                        if nx < 0 || ny < 0 || nx >= bw as i64 || ny >= bh as i64 {
                            continue;
                        }
                        let nb = ny as usize * bw + nx as usize;
                        if !seen[nb] && kinds[nb] == kind {
                            seen[nb] = true;
                            stack.push(nb);
                        }
                    }
                }
            }
            if n < self.min_blocks {
                continue;
            }
            let mut b = PixelBox {
                x0: (x0 * BLOCK) as u32,
                y0: (y0 * BLOCK) as u32,
                x1: (x1 * BLOCK) as u32,
                y1: (y1 * BLOCK) as u32,
            };
            if kind == Kind::Blank {
                b = refine_blank(rgb, w, h, b);
            }
            out.push(b);
        }
        out
    }
}

impl RegionDetector {
    /// Whether block (`bx`, `by`) ramps: a moderate mean gradient with almost no curvature.
    fn ramps(&self, rgb: &[u8], w: usize, h: usize, bx: usize, by: usize) -> bool {
        let g = |x: usize, y: usize| {
            let i = (y * w + x) * 3;
            (f64::from(rgb[i]) * 77.0
                + f64::from(rgb[i + 1]) * 150.0
                + f64::from(rgb[i + 2]) * 29.0)
                / 256.0
        };
        let (x0, y0) = (bx * BLOCK, by * BLOCK);
        if x0 == 0 || y0 == 0 || x0 + BLOCK + 1 >= w || y0 + BLOCK + 1 >= h {
            return false;
        }
        let (mut grad, mut lap) = (0.0, 0.0);
        for y in y0..y0 + BLOCK {
            for x in x0..x0 + BLOCK {
                let c = g(x, y);
                grad += (g(x + 1, y) - c).abs() + (g(x, y + 1) - c).abs();
                lap += (4.0 * c - g(x - 1, y) - g(x + 1, y) - g(x, y - 1) - g(x, y + 1)).abs();
            }
        }
        let n = (BLOCK * BLOCK) as f64;
        let (grad, lap) = (grad / n, lap / n);
        (self.blur_gradient[0]..=self.blur_gradient[1]).contains(&grad)
            && lap <= self.blur_sharpness * grad
    }
}

/// Tightens a blank region's box to the black pixels within 3 px of its block box.
fn refine_blank(rgb: &[u8], w: usize, h: usize, b: PixelBox) -> PixelBox {
    let (gx0, gy0) = (
        b.x0.saturating_sub(3) as usize,
        b.y0.saturating_sub(3) as usize,
    );
    let (gx1, gy1) = (((b.x1 + 3) as usize).min(w), ((b.y1 + 3) as usize).min(h));
    let black = |x: usize, y: usize| {
        let i = (y * w + x) * 3;
        rgb[i] == 0 && rgb[i + 1] == 0 && rgb[i + 2] == 0
    };
    // A row or column belongs to the region when most of its span inside the box is black.
    let col_black = |x: usize| {
        let n = (b.y0..b.y1).filter(|&y| black(x, y as usize)).count();
        2 * n >= (b.y1 - b.y0) as usize
    };
    let row_black = |y: usize| {
        let n = (b.x0..b.x1).filter(|&x| black(x as usize, y)).count();
        2 * n >= (b.x1 - b.x0) as usize
    };
    let x0 = (gx0..gx1).find(|&x| col_black(x)).unwrap_or(b.x0 as usize);
    let x1 = (gx0..gx1)
        .rev()
        .find(|&x| col_black(x))
        .map_or(b.x1 as usize, |x| x + 1);
    let y0 = (gy0..gy1).find(|&y| row_black(y)).unwrap_or(b.y0 as usize);
    let y1 = (gy0..gy1)
        .rev()
        .find(|&y| row_black(y))
        .map_or(b.y1 as usize, |y| y + 1);
    if x1 <= x0 || y1 <= y0 {
        return b;
    }
    PixelBox {
        x0: x0 as u32,
        y0: y0 as u32,
        x1: x1 as u32,
        y1: y1 as u32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A synthetic "rendered" image: smooth gradients and a sharp-edged object, no pure black.
    fn scene(w: usize, h: usize) -> Vec<u8> {
        let mut rgb = vec![0u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) * 3;
                let on_object = (100..140).contains(&x) && (60..120).contains(&y);
                let (r, g, b) = if on_object {
                    (200, 30, 30)
                } else if y < h / 2 {
                    (120, 160, (200 + y / 4) as u8)
                } else {
                    (60 + (x / 8) as u8, 60, 62)
                };
                rgb[i..i + 3].copy_from_slice(&[r, g, b]);
            }
        }
        rgb
    }

    fn fill(rgb: &mut [u8], w: usize, b: PixelBox, noise: bool, seed: u64) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                let i = (y as usize * w + x as usize) * 3;
                for c in 0..3 {
                    rgb[i + c] = if noise { rng.random() } else { 0 };
                }
            }
        }
    }

    #[test]
    fn a_clean_image_has_no_regions() {
        let rgb = scene(320, 240);
        assert!(RegionDetector::default().regions(&rgb, 320, 240).is_empty());
    }

    #[test]
    fn black_regions_are_found_to_the_pixel() {
        let (w, h) = (320, 240);
        let mut rgb = scene(w, h);
        let a = PixelBox {
            x0: 97,
            y0: 57,
            x1: 143,
            y1: 123,
        };
        let b = PixelBox {
            x0: 250,
            y0: 30,
            x1: 261,
            y1: 49,
        };
        fill(&mut rgb, w, a, false, 0);
        fill(&mut rgb, w, b, false, 0);
        let mut found = RegionDetector::default().regions(&rgb, w as u32, h as u32);
        found.sort_by_key(|r| r.x0);
        assert_eq!(found, vec![a, b]);
    }

    #[test]
    fn noise_regions_are_found_to_the_block() {
        let (w, h) = (320, 240);
        let mut rgb = scene(w, h);
        let a = PixelBox {
            x0: 40,
            y0: 140,
            x1: 80,
            y1: 200,
        };
        fill(&mut rgb, w, a, true, 7);
        let found = RegionDetector::default().regions(&rgb, w as u32, h as u32);
        assert_eq!(found.len(), 1, "{found:?}");
        let r = found[0];
        for (got, want) in [(r.x0, a.x0), (r.y0, a.y0), (r.x1, a.x1), (r.y1, a.y1)] {
            assert!(got.abs_diff(want) <= 4, "{r:?} vs {a:?}");
        }
    }

    #[test]
    fn an_aliased_two_colour_pattern_is_not_noise() {
        // A yellow lane marking at a grazing angle, aliased into a pixel checkerboard over the
        // asphalt: sharp edges everywhere, but two colours (and a little shading).
        let (w, h) = (320, 240);
        let mut rgb = scene(w, h);
        for y in 130..142 {
            for x in 208..224 {
                let i = (y * w + x) * 3;
                let shade = ((x + y) % 3) as u8;
                let c = if (x + y) % 2 == 0 {
                    [167 + shade, 128, 17]
                } else {
                    [56, 56 + shade, 58]
                };
                rgb[i..i + 3].copy_from_slice(&c);
            }
        }
        assert!(RegionDetector::default().regions(&rgb, 320, 240).is_empty());
        // Without the colour test it would have been taken for painted noise.
        let colour_blind = RegionDetector {
            noise_colours: 0,
            ..RegionDetector::default()
        };
        assert!(!colour_blind.regions(&rgb, 320, 240).is_empty());
    }

    #[test]
    fn specks_below_the_minimum_are_ignored() {
        let (w, h) = (320, 240);
        let mut rgb = scene(w, h);
        fill(
            &mut rgb,
            w,
            PixelBox {
                x0: 10,
                y0: 10,
                x1: 13,
                y1: 13,
            },
            false,
            0,
        );
        assert!(RegionDetector::default().regions(&rgb, 320, 240).is_empty());
    }

    #[test]
    fn short_buffers_give_no_regions() {
        assert!(
            RegionDetector::default()
                .regions(&[0; 30], 320, 240)
                .is_empty()
        );
    }
}
