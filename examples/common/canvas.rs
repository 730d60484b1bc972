//! An RGB raster for the examples' pictures: dots, lines, squares, text in
//! the 8×8 public-domain bitmap font of `font8x8`, written as a PNG by the
//! `png` crate (both are dev-dependencies: the library itself draws nothing).
#![allow(dead_code)]

use font8x8::{UnicodeFonts, BASIC_FONTS};

pub struct Canvas {
    pub w: usize,
    pub h: usize,
    /// Row-major, top row first, three bytes a pixel.
    pub rgb: Vec<u8>,
}

impl Canvas {
    pub fn new(w: usize, h: usize) -> Canvas {
        Canvas {
            w,
            h,
            rgb: vec![255; w * h * 3],
        }
    }

    pub fn dot(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3], width: i64) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for dx in 0..width {
                for dy in 0..width {
                    self.dot(
                        x.round() as i64 + dx - width / 2,
                        y.round() as i64 + dy - width / 2,
                        c,
                    );
                }
            }
        }
    }

    pub fn square(&mut self, (x, y): (f64, f64), r: i64, c: [u8; 3]) {
        for dx in -r..=r {
            for dy in -r..=r {
                self.dot(x.round() as i64 + dx, y.round() as i64 + dy, c);
            }
        }
    }

    /// Text with its top-left corner at (x, y); `vertical` runs it upward.
    pub fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3], vertical: bool) {
        for (k, ch) in s.chars().enumerate() {
            let glyph = BASIC_FONTS
                .get(ch)
                .or_else(|| BASIC_FONTS.get('?'))
                .unwrap();
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        let (u, v) = (k as i64 * 8 + col, row as i64);
                        if vertical {
                            self.dot(x + v, y - u, c);
                        } else {
                            self.dot(x + u, y + v, c);
                        }
                    }
                }
            }
        }
    }

    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().expect("PNG header");
        writer.write_image_data(&self.rgb).expect("PNG data");
        writer.finish().expect("PNG end");
        out
    }
}
