//! A binary occupancy bitmap (1 = obstacle) with PNG input and output.
//!
//! World coordinates are pixels with the origin at the bottom-left corner and y up; the PNG
//! is stored top row first, so a person opening it sees the map the right way up.

use std::path::Path;

use crate::base::InputError;

/// An axis-aligned rectangle of obstacle pixels, `[x0, x1) × [y0, y1)` in world pixels.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rect {
    /// Left edge (inclusive), px.
    pub x0: u32,
    /// Bottom edge (inclusive), px.
    pub y0: u32,
    /// Right edge (exclusive), px.
    pub x1: u32,
    /// Top edge (exclusive), px.
    pub y1: u32,
}

/// A width × height grid of cells, each free (0) or occupied (1).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    width: u32,
    height: u32,
    /// Row-major from the bottom row (y = 0) up.
    cells: Vec<u8>,
}

impl OccupancyMap {
    /// An empty (all free) map.
    pub fn empty(width: u32, height: u32) -> Self {
        Self { width, height, cells: vec![0; (width as usize) * (height as usize)] }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Marks every pixel of `r` (clipped to the map) as an obstacle.
    pub fn fill_rect(&mut self, r: Rect) {
        for y in r.y0.min(self.height)..r.y1.min(self.height) {
            let row = y as usize * self.width as usize;
            for x in r.x0.min(self.width)..r.x1.min(self.width) {
                self.cells[row + x as usize] = 1;
            }
        }
    }

    /// Whether pixel (x, y) is an obstacle; pixels outside the map count as obstacles.
    #[inline]
    pub fn is_occupied(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return true;
        }
        self.cells[y as usize * self.width as usize + x as usize] != 0
    }

    /// Fraction of occupied pixels, in [0, 1].
    pub fn density(&self) -> f64 {
        let occ = self.cells.iter().filter(|&&c| c != 0).count();
        occ as f64 / self.cells.len().max(1) as f64
    }

    /// Reads a PNG (or any grayscale-convertible image): dark pixels (< 128) are obstacles.
    pub fn load_png(path: &Path) -> Result<Self, InputError> {
        let img = image::open(path).map_err(|e| InputError::new(path, "image", format!("cannot read map image: {e}")))?.to_luma8();
        let (w, h) = img.dimensions();
        let mut map = Self::empty(w, h);
        for (x, row_top, px) in img.enumerate_pixels() {
            if px.0[0] < 128 {
                let y = h - 1 - row_top;
                map.cells[y as usize * w as usize + x as usize] = 1;
            }
        }
        Ok(map)
    }

    /// Encodes the map as a binary PBM (P4, bits packed most significant first), the file's
    /// first row being y = 0: the format the OMPL driver of `bench ompl` reads.
    pub fn to_pbm_bytes(&self) -> Vec<u8> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut bytes = format!("P4\n{w} {h}\n").into_bytes();
        let row_bytes = w.div_ceil(8);
        for y in 0..h {
            let mut row = vec![0u8; row_bytes];
            for x in 0..w {
                if self.is_occupied(x as i64, y as i64) {
                    row[x / 8] |= 0x80 >> (x % 8);
                }
            }
            bytes.extend_from_slice(&row);
        }
        bytes
    }

    /// Encodes the map as an 8-bit grayscale PNG (black obstacles on white, top row first).
    pub fn to_png_bytes(&self) -> Vec<u8> {
        let mut img = image::GrayImage::new(self.width, self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                let v = if self.is_occupied(x as i64, y as i64) { 0 } else { 255 };
                img.put_pixel(x, self.height - 1 - y, image::Luma([v]));
            }
        }
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png).expect("PNG encoding into memory cannot fail");
        out.into_inner()
    }

    /// Writes the map as a PNG file.
    pub fn save_png(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_png_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pbm_rows_start_at_y_zero_and_pack_msb_first() {
        let mut m = OccupancyMap::empty(10, 3);
        m.fill_rect(Rect { x0: 0, y0: 0, x1: 1, y1: 1 });
        m.fill_rect(Rect { x0: 9, y0: 2, x1: 10, y1: 3 });
        let bytes = m.to_pbm_bytes();
        let header = b"P4\n10 3\n";
        assert_eq!(&bytes[..header.len()], header);
        // Two bytes a row: pixel (0, 0) is the first row's top bit, (9, 2) the last row's second byte's bit 6.
        assert_eq!(&bytes[header.len()..], &[0x80, 0x00, 0x00, 0x00, 0x00, 0x40]);
    }

    #[test]
    fn png_round_trip_keeps_orientation() {
        let mut m = OccupancyMap::empty(20, 10);
        m.fill_rect(Rect { x0: 2, y0: 1, x1: 5, y1: 3 });
        let p = std::env::temp_dir().join(format!("reachgrasp-unit-{}-m.png", std::process::id()));
        m.save_png(&p).unwrap();
        let back = OccupancyMap::load_png(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        assert_eq!(back, m);
        assert!(back.is_occupied(2, 1));
        assert!(!back.is_occupied(2, 3));
        assert!(back.is_occupied(-1, 0), "outside the map counts as occupied");
        assert!((m.density() - 6.0 / 200.0).abs() < 1e-12);
    }
}
