//! The video mosaic: three camera frames side by side, boxes drawn over them, and a status strip
//! with pedal and steer bars and the speed in digits (a 3×5 pixel font, scaled).

use crate::deficit::PixelBox;

/// Height of the status strip (px).
pub const STRIP_PX: u32 = 32;

/// An RGB canvas.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB bytes.
    pub rgb: Vec<u8>,
}

impl Canvas {
    /// A black canvas.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            rgb: vec![0; (width * height * 3) as usize],
        }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = ((y as u32 * self.width + x as u32) * 3) as usize;
        self.rgb[i..i + 3].copy_from_slice(&c);
    }

    /// Copies an image in at (`x0`, `y0`).
    pub fn blit(&mut self, x0: u32, y0: u32, width: u32, height: u32, rgb: &[u8]) {
        for y in 0..height.min(self.height.saturating_sub(y0)) {
            for x in 0..width.min(self.width.saturating_sub(x0)) {
                let s = ((y * width + x) * 3) as usize;
                if s + 3 <= rgb.len() {
                    let d = (((y0 + y) * self.width + x0 + x) * 3) as usize;
                    self.rgb[d..d + 3].copy_from_slice(&rgb[s..s + 3]);
                }
            }
        }
    }

    /// A rectangle outline offset by (`dx`, `dy`).
    pub fn outline(&mut self, b: PixelBox, dx: u32, dy: u32, c: [u8; 3]) {
        let (x0, y0) = (i64::from(b.x0 + dx), i64::from(b.y0 + dy));
        let (x1, y1) = (i64::from(b.x1 + dx) - 1, i64::from(b.y1 + dy) - 1);
        for x in x0..=x1 {
            self.put(x, y0, c);
            self.put(x, y1, c);
        }
        for y in y0..=y1 {
            self.put(x0, y, c);
            self.put(x1, y, c);
        }
    }

    /// A filled rectangle.
    pub fn fill(&mut self, x0: i64, y0: i64, w: i64, h: i64, c: [u8; 3]) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.put(x, y, c);
            }
        }
    }

    /// Digits and a few letters in a 3×5 font at `scale`.
    pub fn text(&mut self, x0: i64, y0: i64, text: &str, scale: i64, c: [u8; 3]) {
        let mut x = x0;
        for ch in text.chars() {
            let rows = glyph(ch);
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits & (0b100 >> col) != 0 {
                        self.fill(x + col * scale, y0 + r as i64 * scale, scale, scale, c);
                    }
                }
            }
            x += 4 * scale;
        }
    }
}

/// Rows of a 3×5 glyph (bit 2 is the left column).
fn glyph(ch: char) -> [u8; 5] {
    match ch {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        '.' => [0, 0, 0, 0, 0b010],
        'K' | 'k' => [0b101, 0b110, 0b100, 0b110, 0b101],
        'M' | 'm' => [0b101, 0b111, 0b111, 0b101, 0b101],
        'H' | 'h' => [0b101, 0b101, 0b111, 0b101, 0b101],
        'R' | 'r' => [0b110, 0b101, 0b110, 0b101, 0b101],
        'C' | 'c' => [0b111, 0b100, 0b100, 0b100, 0b111],
        'O' | 'o' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '/' => [0b001, 0b001, 0b010, 0b100, 0b100],
        _ => [0; 5],
    }
}

/// What the strip shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Throttle.
    pub throttle: f64,
    /// Brake.
    pub brake: f64,
    /// Steer (−1 left … 1 right).
    pub steer: f64,
    /// LLM-RCO has control.
    pub overriding: bool,
}

/// One camera's part of the mosaic.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// RGB.
    pub rgb: &'a [u8],
    /// Detection boxes.
    pub detections: &'a [PixelBox],
    /// Deficit regions.
    pub deficits: &'a [PixelBox],
}

/// The mosaic of `views` side by side with the status strip below; even dimensions for H.264.
pub fn compose(views: &[View<'_>], status: &Status) -> Canvas {
    let w: u32 = views.iter().map(|v| v.width).sum::<u32>().max(2) & !1;
    let h: u32 = (views.iter().map(|v| v.height).max().unwrap_or(0) + STRIP_PX) & !1;
    let mut c = Canvas::new(w, h);
    let mut x = 0;
    for v in views {
        c.blit(x, 0, v.width, v.height, v.rgb);
        for b in v.detections {
            c.outline(*b, x, 0, [255, 220, 0]);
        }
        for b in v.deficits {
            c.outline(*b, x, 0, [255, 40, 40]);
        }
        x += v.width;
    }
    let y = i64::from(h - STRIP_PX) + 4;
    let bar = |v: f64| (v.clamp(0.0, 1.0) * 100.0) as i64;
    c.fill(8, y, 100, 8, [40, 40, 40]);
    c.fill(8, y, bar(status.throttle), 8, [40, 200, 60]);
    c.fill(8, y + 12, 100, 8, [40, 40, 40]);
    c.fill(8, y + 12, bar(status.brake), 8, [230, 40, 40]);
    // Steer: a marker on a centred track.
    c.fill(120, y + 6, 100, 4, [40, 40, 40]);
    c.fill(
        168 + (status.steer.clamp(-1.0, 1.0) * 48.0) as i64,
        y,
        4,
        16,
        [230, 230, 230],
    );
    c.text(
        240,
        y,
        &format!("{:.0} KM/H", status.speed_mps * 3.6),
        3,
        [230, 230, 230],
    );
    if status.overriding {
        c.text(i64::from(w) - 80, y, "RCO", 3, [255, 80, 80]);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mosaic_places_views_boxes_and_bars() {
        let rgb = vec![100u8; 20 * 10 * 3];
        let b = PixelBox {
            x0: 2,
            y0: 2,
            x1: 6,
            y1: 6,
        };
        let views = [
            View {
                width: 20,
                height: 10,
                rgb: &rgb,
                detections: &[],
                deficits: &[b],
            },
            View {
                width: 20,
                height: 10,
                rgb: &rgb,
                detections: &[b],
                deficits: &[],
            },
        ];
        let c = compose(
            &views,
            &Status {
                speed_mps: 10.0,
                throttle: 0.5,
                brake: 0.0,
                steer: 0.0,
                overriding: true,
            },
        );
        assert_eq!((c.width, c.height), (40, 42));
        let px = |x: u32, y: u32| {
            let i = ((y * c.width + x) * 3) as usize;
            [c.rgb[i], c.rgb[i + 1], c.rgb[i + 2]]
        };
        assert_eq!(px(2, 2), [255, 40, 40], "deficit outline on the first view");
        assert_eq!(px(22, 2), [255, 220, 0], "detection outline on the second");
        assert_eq!(px(10, 5), [100, 100, 100], "the frame itself");
        assert_eq!(px(8 + 10, 10 + 4), [40, 200, 60], "throttle bar");
    }
}
