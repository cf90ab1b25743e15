//! Plots as data → SVG text and PNG bytes (plotters; text in DejaVu Sans, embedded, so a PNG is
//! the same bytes on every machine). Each kind of plot draws once onto any plotters backend.

use plotters::coord::Shift;
use plotters::prelude::*;

/// The font every plot uses (DejaVu Sans, `assets/fonts/`, its licence beside it).
pub(crate) const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
// registered under the generic name, so the SVGs ask browsers for their own sans-serif
pub(crate) const FAMILY: &str = "sans-serif";

pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded font parses"));
    });
}

/// A colour per series (colour-blind-safe Okabe–Ito order).
fn colour(k: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
    ];
    C[k % C.len()]
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that draws itself onto a drawing area.
pub trait Plot {
    /// Width and height, px.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// A plot that could not be drawn or encoded.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The plotting backend refused a drawing (`format`: SVG or PNG).
    #[error("drawing the {format}: {source}")]
    Draw {
        format: &'static str,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The PNG encoder failed.
    #[error(transparent)]
    Png(#[from] png::EncodingError),
}

fn draw_error<E: std::error::Error + Send + Sync + 'static>(format: &'static str) -> impl Fn(E) -> RenderError {
    move |e| RenderError::Draw { format, source: Box::new(e) }
}

/// Renders `plot` as (SVG text, PNG bytes).
pub fn render(plot: &impl Plot) -> Result<(String, Vec<u8>), RenderError> {
    let (svg, raster) = draw(plot)?;
    Ok((svg, encode_png(&raster)?))
}

/// A plot drawn as pixels: 8-bit RGB, row by row.
#[derive(Debug)]
pub struct Raster {
    rgb: Vec<u8>,
    width: u32,
    height: u32,
}

/// Draws `plot` as (SVG text, pixels for [`encode_png`]).
pub fn draw(plot: &impl Plot) -> Result<(String, Raster), RenderError> {
    register_font();
    let (w, h) = plot.size();
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        plot.draw(&area)
            .map_err(draw_error("SVG"))?;
        area.present()
            .map_err(draw_error("SVG"))?;
    }
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let font = ab_glyph::FontRef::try_from_slice(FONT).map_err(draw_error("PNG"))?;
        let backend = super::glyphs::TrueText {
            inner: BitMapBackend::with_buffer(&mut rgb, (w, h)),
            font,
        };
        let area = backend.into_drawing_area();
        plot.draw(&area)
            .map_err(draw_error("PNG"))?;
        area.present()
            .map_err(draw_error("PNG"))?;
    }
    Ok((svg, Raster { rgb, width: w, height: h }))
}

/// The PNG of `raster` (RGB, 8 bits, the encoder's default compression: the same bytes on
/// every machine).
pub fn encode_png(raster: &Raster) -> Result<Vec<u8>, RenderError> {
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, raster.width, raster.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&raster.rgb)?;
    }
    Ok(png_bytes)
}

/// Tick label: integers without a decimal point, others to 3 significant digits.
fn tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 * v.abs().max(1.0) {
        format!("{}", v.round() as i64)
    } else {
        let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
        let t = format!("{v:.digits$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    }
}

/// The name of the category at axis position `v` (categories sit at 0, 1, …), or "" between
/// them and beyond them.
fn category(names: &[String], v: f64) -> String {
    let k = v.round();
    if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
        names[k as usize].clone()
    } else {
        String::new()
    }
}

fn font(size: f64) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// One named series of (x, y) points; `None` leaves a gap (e.g. an infeasible subset).
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, Option<f64>)>,
}

/// y against x, one line (with markers) per series.
#[derive(Debug, Clone)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

impl Plot for LineChart {
    fn size(&self) -> (u32, u32) {
        (720, 440)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        area.fill(&WHITE)?;
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().filter_map(|&(x, y)| y.map(|y| (x, y))));
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        // x spans every point, defined or not (a gap at the start shows as such)
        for &(x, _) in self.series.iter().flat_map(|s| s.points.iter()) {
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
        if !x0.is_finite() {
            (x0, x1) = (0.0, 1.0);
        }
        if !y0.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        // the axis includes 0 (costs and shares are ≥ 0), so a flat curve shows at its level
        let y0 = y0.min(0.0);
        let pad = ((y1 - y0) * 0.08)
            .max(1e-9)
            .max(if y1 == y0 { 1.0 } else { 0.0 });
        let y1 = y1 + pad;
        let y0 = if y0 < 0.0 { y0 - pad } else { y0 };
        let x_pad = ((x1 - x0) * 0.03).max(0.5);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, font(20.0))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0 - x_pad..x1 + x_pad, y0..y1)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(font(13.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        for (k, s) in self.series.iter().enumerate() {
            let c = colour(k);
            // contiguous runs of defined points
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for &(x, y) in &s.points {
                match y {
                    Some(y) => runs.last_mut().expect("one run").push((x, y)),
                    None if !runs.last().expect("one run").is_empty() => runs.push(Vec::new()),
                    None => {}
                }
            }
            let mut first = true;
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
                let line = chart.draw_series(LineSeries::new(run.clone(), c.stroke_width(2)))?;
                if first {
                    line.label(s.name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                    });
                    first = false;
                }
                chart.draw_series(run.into_iter().map(|p| Circle::new(p, 3, c.filled())))?;
            }
        }
        if self.series.len() > 1 {
            chart
                .configure_series_labels()
                .label_font(font(12.0))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        Ok(())
    }
}

/// Bars per category, with an optional line over them (e.g. the cumulative share).
#[derive(Debug, Clone)]
pub struct BarChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub values: Vec<f64>,
    /// A second quantity over the same categories, drawn as a line.
    pub line: Option<(String, Vec<f64>)>,
    pub bar_name: String,
    /// An interval [low, high] per bar, drawn as an error bar (empty: none).
    pub errors: Vec<[f64; 2]>,
}

impl Plot for BarChart {
    fn size(&self) -> (u32, u32) {
        (720, 420)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        area.fill(&WHITE)?;
        let n = self.categories.len().max(1);
        let all = self
            .values
            .iter()
            .chain(self.line.iter().flat_map(|l| l.1.iter()))
            .chain(self.errors.iter().flatten().filter(|v| v.is_finite()));
        let lo = all.clone().fold(0.0f64, |a, &v| a.min(v));
        let hi = all.fold(0.0f64, |a, &v| a.max(v));
        let pad = ((hi - lo) * 0.08).max(1e-9);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, font(20.0))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(
                -0.5f64..n as f64 - 0.5,
                (lo - if lo < 0.0 { pad } else { 0.0 })..hi + pad,
            )?;
        let cats = self.categories.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE)
            .y_label_formatter(&tick)
            .x_labels(n)
            .x_label_formatter(&move |x| category(&cats, *x))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(font(12.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        let c = colour(0);
        chart
            .draw_series(self.values.iter().enumerate().map(|(k, &v)| {
                Rectangle::new(
                    [(k as f64 - 0.35, 0.0), (k as f64 + 0.35, v)],
                    c.mix(0.8).filled(),
                )
            }))?
            .label(self.bar_name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        for (k, &[lo, hi]) in self.errors.iter().enumerate().filter(|(_, e)| e.iter().all(|v| v.is_finite())) {
            let x = k as f64;
            for seg in [[(x, lo), (x, hi)], [(x - 0.12, lo), (x + 0.12, lo)], [(x - 0.12, hi), (x + 0.12, hi)]] {
                chart.draw_series(std::iter::once(PathElement::new(seg.to_vec(), BLACK.stroke_width(1))))?;
            }
        }
        if let Some((name, line)) = &self.line {
            let c2 = colour(1);
            let pts: Vec<(f64, f64)> = line
                .iter()
                .enumerate()
                .map(|(k, &v)| (k as f64, v))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), c2.stroke_width(2)))?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c2.stroke_width(2))
                });
            chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c2.filled())))?;
            chart
                .configure_series_labels()
                .label_font(font(12.0))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::MiddleRight)
                .draw()?;
        }
        Ok(())
    }
}

/// A grid of yes / no / unknown cells (rows × columns), e.g. force closure per object and
/// single synergy.
#[derive(Debug, Clone)]
pub struct Grid {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub rows: Vec<String>,
    pub cols: Vec<String>,
    pub cells: Vec<Vec<Option<bool>>>,
    /// Legend words for true and false.
    pub yes: String,
    pub no: String,
}

/// Width of the strip right of a grid that holds its legend, outside every cell.
const GRID_LEGEND_WIDTH: u32 = 150;

impl Plot for Grid {
    fn size(&self) -> (u32, u32) {
        (760 + GRID_LEGEND_WIDTH, (120 + 14 * self.rows.len()).max(300) as u32)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        area.fill(&WHITE)?;
        let (nr, nc) = (self.rows.len().max(1), self.cols.len().max(1));
        let (grid_area, legend_area) = area.split_horizontally(self.size().0 - GRID_LEGEND_WIDTH);
        let mut chart = ChartBuilder::on(&grid_area)
            .caption(&self.title, font(20.0))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(130)
            .build_cartesian_2d(-0.5f64..nc as f64 - 0.5, -0.5f64..nr as f64 - 0.5)?;
        let (cols, rows) = (self.cols.clone(), self.rows.clone());
        let label = |names: Vec<String>| move |v: &f64| category(&names, *v);
        // rows top to bottom: row i at y = nr − 1 − i
        let rows_rev: Vec<String> = rows.iter().rev().cloned().collect();
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nc)
            .y_labels(nr)
            .x_label_formatter(&label(cols))
            .y_label_formatter(&label(rows_rev))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(font(11.0))
            .axis_desc_style(font(14.0))
            .draw()?;
        let (yes, no, unknown) = (colour(2), RGBColor(220, 220, 220), RGBColor(255, 255, 255));
        for (i, row) in self.cells.iter().enumerate() {
            let y = (nr - 1 - i) as f64;
            chart.draw_series(row.iter().enumerate().map(|(j, v)| {
                let c = match v {
                    Some(true) => yes,
                    Some(false) => no,
                    None => unknown,
                };
                Rectangle::new(
                    [(j as f64 - 0.45, y - 0.42), (j as f64 + 0.45, y + 0.42)],
                    c.filled(),
                )
            }))?;
        }
        // the legend in its own strip, level with the first rows
        for (k, (text, c)) in [(&self.yes, yes), (&self.no, no)].into_iter().enumerate() {
            let y = 56 + 20 * k as i32;
            legend_area.draw(&Rectangle::new([(6, y - 6), (18, y + 6)], c.filled()))?;
            legend_area.draw(&Text::new(text.clone(), (24, y - 7), font(12.0)))?;
        }
        Ok(())
    }
}

/// A matrix of numbers as coloured cells, white at `range.0` to dark blue at `range.1` (a
/// colour bar on the right says so), each cell's value written in it; e.g. how alike two sets
/// of synergies are. Columns are numbered; row i is labelled "i  name".
#[derive(Debug, Clone)]
pub struct HeatMap {
    pub title: String,
    pub names: Vec<String>,
    /// names × names; None: no value.
    pub cells: Vec<Vec<Option<f64>>>,
    pub range: (f64, f64),
}

/// Width of the strip right of a heat map that holds its colour bar.
const HEAT_LEGEND_WIDTH: u32 = 90;

impl HeatMap {
    fn fill(&self, v: f64) -> RGBColor {
        let (lo, hi) = self.range;
        let t = if hi > lo { ((v - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 1.0 };
        let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
        RGBColor(mix(255.0, 8.0), mix(255.0, 48.0), mix(255.0, 107.0))
    }
}

impl Plot for HeatMap {
    fn size(&self) -> (u32, u32) {
        let n = self.names.len() as u32;
        ((300 + 56 * n).max(520) + HEAT_LEGEND_WIDTH, (130 + 34 * n).max(300))
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        area.fill(&WHITE)?;
        let n = self.names.len().max(1);
        let (map_area, legend_area) = area.split_horizontally(self.size().0 - HEAT_LEGEND_WIDTH);
        let mut chart = ChartBuilder::on(&map_area)
            .caption(&self.title, font(18.0))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(210)
            .build_cartesian_2d(-0.5f64..n as f64 - 0.5, -0.5f64..n as f64 - 0.5)?;
        let rows: Vec<String> = self.names.iter().enumerate().map(|(i, s)| format!("{}  {s}", i + 1)).rev().collect();
        let cols: Vec<String> = (1..=self.names.len()).map(|i| i.to_string()).collect();
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(n)
            .y_labels(n)
            .x_label_formatter(&|v| category(&cols, *v))
            .y_label_formatter(&|v| category(&rows, *v))
            .label_style(font(11.0))
            .draw()?;
        for (i, row) in self.cells.iter().enumerate() {
            let y = (n - 1 - i) as f64;
            for (j, v) in row.iter().enumerate() {
                let x = j as f64;
                let fill = v.map(|v| self.fill(v)).unwrap_or(RGBColor(235, 235, 235));
                chart.draw_series(std::iter::once(Rectangle::new([(x - 0.48, y - 0.46), (x + 0.48, y + 0.46)], fill.filled())))?;
                if let Some(v) = v {
                    let (lo, hi) = self.range;
                    let ink = if hi > lo && (v - lo) / (hi - lo) > 0.55 { WHITE } else { BLACK };
                    let style = font(11.0).color(&ink).pos(plotters::style::text_anchor::Pos::new(plotters::style::text_anchor::HPos::Center, plotters::style::text_anchor::VPos::Center));
                    chart.draw_series(std::iter::once(Text::new(format!("{v:.2}"), (x, y), style)))?;
                }
            }
        }
        // the colour bar: range.1 at the top, range.0 at the bottom
        let (top, height) = (50, 200);
        for step in 0..height {
            let v = self.range.1 - (self.range.1 - self.range.0) * f64::from(step) / f64::from(height - 1);
            legend_area.draw(&Rectangle::new([(10, top + step), (28, top + step + 1)], self.fill(v).filled()))?;
        }
        legend_area.draw(&Rectangle::new([(10, top), (28, top + height)], BLACK.stroke_width(1)))?;
        legend_area.draw(&Text::new(format!("{:.2}", self.range.1), (32, top - 6), font(11.0)))?;
        legend_area.draw(&Text::new(format!("{:.2}", self.range.0), (32, top + height - 6), font(11.0)))?;
        Ok(())
    }
}

/// One panel of stick figures: line segments (mm, two coordinates of a projection), each with
/// the index of the figure (posture) it belongs to.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub segments: Vec<([f64; 2], [f64; 2], usize)>,
}

/// Panels side by side, with one legend entry per figure.
#[derive(Debug, Clone)]
pub struct Sticks {
    pub title: String,
    pub figures: Vec<String>,
    pub panels: Vec<Panel>,
    /// Figures whose segments are drawn without a dot at each end (arrows, not limbs).
    pub undotted: Vec<usize>,
}

/// Height of the legend strip under a [`Sticks`] figure's panels, px.
const STICKS_LEGEND_HEIGHT: u32 = 26;

impl Plot for Sticks {
    fn size(&self) -> (u32, u32) {
        (380 * self.panels.len().max(1) as u32, 440 + STICKS_LEGEND_HEIGHT)
    }
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        area.fill(&WHITE)?;
        let area = area.titled(&self.title, font(20.0))?;
        // the legend in a strip under the panels, where it covers no limb
        let (panels_area, legend_area) = area.split_vertically(area.dim_in_pixel().1.saturating_sub(STICKS_LEGEND_HEIGHT));
        let mut x = 12i32;
        for (k, name) in self.figures.iter().enumerate() {
            let c = colour(k);
            legend_area.draw(&PathElement::new(vec![(x, 12), (x + 18, 12)], c.stroke_width(2)))?;
            legend_area.draw(&Text::new(name.clone(), (x + 24, 6), font(11.0)))?;
            let (w, _) = legend_area.estimate_text_size(name, &font(11.0))?;
            x += 24 + w as i32 + 24;
        }
        let parts = panels_area.split_evenly((1, self.panels.len().max(1)));
        for (p, part) in self.panels.iter().zip(parts.iter()) {
            // equal scales on both axes
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for (a, b, _) in &p.segments {
                for q in [a, b] {
                    for d in 0..2 {
                        lo[d] = lo[d].min(q[d]);
                        hi[d] = hi[d].max(q[d]);
                    }
                }
            }
            if !lo[0].is_finite() {
                (lo, hi) = ([0.0; 2], [1.0; 2]);
            }
            let span = (hi[0] - lo[0]).max(hi[1] - lo[1]) * 0.55 + 5.0;
            let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
            let mut chart = ChartBuilder::on(part)
                .caption(&p.title, font(15.0))
                .margin(8)
                .x_label_area_size(40)
                .y_label_area_size(52)
                .build_cartesian_2d(mid[0] - span..mid[0] + span, mid[1] - span..mid[1] + span)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_label_formatter(&tick)
                .y_label_formatter(&tick)
                .x_desc(&p.x_label)
                .y_desc(&p.y_label)
                .label_style(font(11.0))
                .axis_desc_style(font(13.0))
                .draw()?;
            for k in 0..self.figures.len() {
                let c = colour(k);
                let segs: Vec<_> = p.segments.iter().filter(|s| s.2 == k).collect();
                if segs.is_empty() {
                    continue;
                }
                if !self.undotted.contains(&k) {
                    chart.draw_series(segs.iter().flat_map(|(a, b, _)| {
                        [
                            Circle::new((a[0], a[1]), 2, c.filled()),
                            Circle::new((b[0], b[1]), 2, c.filled()),
                        ]
                    }))?;
                }
                chart.draw_series(segs.iter().map(|(a, b, _)| {
                    PathElement::new(vec![(a[0], a[1]), (b[0], b[1])], c.stroke_width(2))
                }))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x of every `<text>` holding `needle` in an SVG.
    fn xs(svg: &str, needle: &str) -> Vec<f64> {
        let attr = |tag: &str, name: &str| -> Option<f64> {
            let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
            tag[at..].split('"').next()?.parse().ok()
        };
        svg.split("<text")
            .skip(1)
            .filter(|t| t.split("</text>").next().is_some_and(|t| t.contains(needle)))
            .filter_map(|t| attr(t, "x"))
            .collect()
    }

    #[test]
    fn a_grids_legend_stands_right_of_every_cell() {
        let n = 40;
        let grid = Grid {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            rows: (0..n).map(|i| format!("row{i}")).collect(),
            cols: (0..15).map(|j| format!("S{}", j + 1)).collect(),
            // every cell filled, the last rows too (where a legend inside would sit)
            cells: vec![vec![Some(false); 15]; n],
            yes: "LEGEND-YES".into(),
            no: "LEGEND-NO".into(),
        };
        let (svg, _) = render(&grid).unwrap();
        let (yes, no) = (xs(&svg, "LEGEND-YES"), xs(&svg, "LEGEND-NO"));
        // cells: the rectangles left of the legend strip; the strip's own squares are right of it
        let strip = (grid.size().0 - GRID_LEGEND_WIDTH) as f64;
        let cells_right = svg
            .split("<rect")
            .skip(1)
            .filter_map(|r| {
                let x: f64 = r.split(" x=\"").nth(1)?.split('"').next()?.parse().ok()?;
                let w: f64 = r.split(" width=\"").nth(1)?.split('"').next()?.parse().ok()?;
                // (the page's white background spans the whole figure: not a cell)
                (x < strip && w < strip).then_some(x + w)
            })
            .fold(0.0, f64::max);
        assert!(cells_right <= strip, "a cell reaches into the legend strip: {cells_right} > {strip}");
        assert_eq!((yes.len(), no.len()), (1, 1), "one label each");
        assert!(yes[0] > strip && no[0] > strip, "legend at {yes:?}/{no:?}, strip from {strip}");
    }
}
