//! Text in the PNGs drawn where its glyphs belong. plotters 0.3.7's ab_glyph text drops each
//! glyph's left side bearing and rounds its pen position down, so a bitmap label reads "S1 0"
//! (DejaVu's "1" sits right of its cell); its SVGs, drawn by the browser, are fine. This
//! backend wraps another and draws text itself, each glyph outlined at its fractional pen
//! position; everything else, and the anchoring of the text box, is as plotters does it.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// `inner`, with its text drawn in `font`.
pub struct TrueText<'f, B> {
    pub inner: B,
    pub font: FontRef<'f>,
}

impl<B: DrawingBackend> DrawingBackend for TrueText<'_, B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }
    fn draw_pixel(&mut self, p: BackendCoord, c: BackendColor) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(p, c)
    }
    fn draw_line<S: BackendStyle>(&mut self, a: BackendCoord, b: BackendCoord, s: &S) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(a, b, s)
    }
    fn draw_rect<S: BackendStyle>(&mut self, a: BackendCoord, b: BackendCoord, s: &S, fill: bool) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(&mut self, path: I, s: &S) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, s)
    }
    fn draw_circle<S: BackendStyle>(&mut self, c: BackendCoord, r: u32, s: &S, fill: bool) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(c, r, s, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(&mut self, v: I, s: &S) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(v, s)
    }
    fn blit_bitmap(&mut self, p: BackendCoord, size: (u32, u32), src: &[u8]) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(p, size, src)
    }

    fn draw_text<T: BackendTextStyle>(&mut self, text: &str, style: &T, pos: BackendCoord) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        // the text box and its anchoring as plotters computes them (advances and kerning)
        let ((min_x, min_y), (max_x, max_y)) =
            style.layout_box(text).map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.inner.get_size();
        let size = style.size() as f32;
        let font = self.font.as_scaled(size);
        let mut pen = 0f32;
        let mut prev = None;
        let mut pixels = Vec::new();
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                pen += font.kern(p, id);
            }
            prev = Some(id);
            // the glyph at its pen position: its bounds carry the left side bearing
            if let Some(g) = font.outline_glyph(id.with_scale_and_position(font.scale(), point(pen, 0.0))) {
                let r = g.px_bounds();
                let (x0, y0) = (r.min.x as i32, (size / 2.0 + r.min.y) as i32);
                g.draw(|x, y, cover| pixels.push((x0 + x as i32, y0 + y as i32, cover)));
            }
            pen += font.h_advance(id);
        }
        for (x, y, cover) in pixels {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let c = BackendColor { alpha: colour.alpha * f64::from(cover), rgb: colour.rgb };
                self.inner.draw_pixel((x, y), c)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::plots::{register_font, FAMILY, FONT};
    use plotters::prelude::*;

    /// The first ink column of each glyph of `text` drawn at 40 px from x = 0, by `draw`.
    fn ink_columns(draw: impl FnOnce(&mut [u8], (u32, u32))) -> Vec<bool> {
        let (w, h) = (200u32, 60u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        draw(&mut rgb, (w, h));
        (0..w as usize)
            .map(|x| (0..h as usize).any(|y| rgb[(y * w as usize + x) * 3] < 128))
            .collect()
    }

    #[test]
    fn glyphs_sit_at_their_pen_position_plus_their_side_bearing() {
        register_font();
        let font = FontRef::try_from_slice(FONT).unwrap();
        let scaled = font.as_scaled(40.0);
        let (one, zero) = (scaled.glyph_id('1'), scaled.glyph_id('0'));
        // where the font puts the ink: "1" from its left side bearing, "0" from the advance
        // of "1" plus its own bearing (DejaVu Sans: "1" has a wide bearing, 0.11 em)
        let want_one = scaled.h_side_bearing(one);
        let want_zero = scaled.h_advance(one) + scaled.kern(one, zero) + scaled.h_side_bearing(zero);
        assert!(want_one > 3.0, "{want_one}");
        let style = TextStyle::from((FAMILY, 40.0).into_font()).color(&BLACK);
        let ink = ink_columns(|buf, size| {
            let mut b = TrueText { inner: BitMapBackend::with_buffer(buf, size), font: font.clone() };
            b.draw_text("10", &style, (0, 0)).unwrap();
        });
        let runs: Vec<usize> = (0..ink.len()).filter(|&x| ink[x] && (x == 0 || !ink[x - 1])).collect();
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert!((runs[0] as f32 - want_one).abs() <= 1.0, "'1' ink at {} px, font says {want_one}", runs[0]);
        assert!((runs[1] as f32 - want_zero).abs() <= 1.0, "'0' ink at {} px, font says {want_zero}", runs[1]);
        // plotters' own text puts the "1" at x = 0, its bearing lost: the bug this fixes
        let plain = ink_columns(|buf, size| {
            let mut b = BitMapBackend::with_buffer(buf, size);
            b.draw_text("10", &style, (0, 0)).unwrap();
        });
        assert!(plain[0] || plain[1], "plotters' own rendering changed: this backend may be unneeded");
    }
}
