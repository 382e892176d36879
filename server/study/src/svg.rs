//! A minimal SVG plotter: panels with linear or logarithmic axes, lines, markers, error bars
//! and a legend. Written here instead of pulling in a plotting crate: it needs no fonts, builds
//! in no time and its output is deterministic text.

use std::fmt::Write;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Line,
    Markers,
    LineMarkers,
    Dashed,
}

#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Symmetric y errors, one per point.
    pub yerr: Option<Vec<f64>>,
    pub style: Style,
    pub color: usize,
}

impl Series {
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        style: Style,
        color: usize,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            yerr: None,
            style,
            color,
        }
    }
    pub fn with_err(mut self, e: Vec<f64>) -> Self {
        self.yerr = Some(e);
        self
    }
}

#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub title: String,
    pub xlabel: String,
    pub ylabel: String,
    pub logx: bool,
    pub logy: bool,
    pub series: Vec<Series>,
}

const COLORS: &[&str] = &[
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs();
    if !(1e-3..1e4).contains(&magnitude) {
        let exponent = magnitude.log10().floor();
        let mantissa = v / 10f64.powf(exponent);
        if (mantissa.abs() - 1.0).abs() < 1e-9 {
            format!("{}1e{}", if v < 0.0 { "-" } else { "" }, exponent as i64)
        } else {
            format!("{mantissa:.1}e{}", exponent as i64)
        }
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Axis range and ticks.
struct Axis {
    log: bool,
    lo: f64,
    hi: f64,
}

impl Axis {
    fn new(values: &[f64], log: bool) -> Axis {
        let shown: Vec<f64> = values
            .iter()
            .copied()
            .filter(|x| x.is_finite() && (!log || *x > 0.0))
            .collect();
        if shown.is_empty() {
            return Axis {
                log,
                lo: 0.0,
                hi: 1.0,
            };
        }
        let (mut lo, mut hi) = shown
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| {
                let x = if log { x.log10() } else { x };
                (a.0.min(x), a.1.max(x))
            });
        if hi - lo < 1e-12 {
            lo -= 0.5;
            hi += 0.5;
        }
        if log {
            lo = lo.floor();
            hi = hi.ceil();
        } else {
            let pad = 0.05 * (hi - lo);
            lo -= pad;
            hi += pad;
        }
        Axis { log, lo, hi }
    }
    fn map(&self, x: f64) -> Option<f64> {
        let x = if self.log {
            if x <= 0.0 {
                return None;
            }
            x.log10()
        } else {
            x
        };
        x.is_finite().then(|| (x - self.lo) / (self.hi - self.lo))
    }
    fn ticks(&self) -> Vec<(f64, String)> {
        if self.log {
            let n = (self.hi - self.lo).round() as i64;
            let step = ((n as f64) / 6.0).ceil().max(1.0) as i64;
            (0..=n)
                .filter(|k| k % step == 0)
                .map(|k| {
                    let e = self.lo + k as f64;
                    (10f64.powf(e), fmt_tick(10f64.powf(e)))
                })
                .collect()
        } else {
            let span = self.hi - self.lo;
            let raw = span / 5.0;
            let mag = 10f64.powf(raw.log10().floor());
            let step = [1.0, 2.0, 5.0, 10.0]
                .iter()
                .map(|m| m * mag)
                .find(|s| *s >= raw)
                .unwrap_or(10.0 * mag);
            let mut t = (self.lo / step).ceil() * step;
            let mut out = Vec::new();
            while t <= self.hi + 1e-9 * step {
                let v = if t.abs() < 1e-12 * step { 0.0 } else { t };
                out.push((v, fmt_tick(v)));
                t += step;
            }
            out
        }
    }
}

/// Width and height of one panel.
const PANEL_SIZE: (f64, f64) = (460.0, 340.0);
/// Space around a panel's plot area: left, right, top, bottom.
const MARGINS: (f64, f64, f64, f64) = (62.0, 14.0, 26.0, 44.0);

/// Renders panels in a grid of `cols` columns.
pub fn render(panels: &[Panel], cols: usize) -> String {
    let (panel_width, panel_height) = PANEL_SIZE;
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (panel_width * cols as f64, panel_height * rows as f64);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    for (i, p) in panels.iter().enumerate() {
        let origin = (
            (i % cols) as f64 * panel_width,
            (i / cols) as f64 * panel_height,
        );
        let plot = PlotArea::new(p, origin);
        plot.frame(&mut s, p);
        plot.open_clip(&mut s);
        for series in &p.series {
            plot.series(&mut s, p, series);
        }
        s.push_str("</g>\n");
        plot.legend(&mut s, p);
    }
    s.push_str("</svg>\n");
    s
}

/// Where one panel draws: its origin, its plot area (x0, y0) .. (x1, y1) and the axes.
struct PlotArea {
    origin: (f64, f64),
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    x_axis: Axis,
    y_axis: Axis,
}

impl PlotArea {
    /// The plot area of panel `p` at `origin`, with axes over its points and error bars.
    fn new(p: &Panel, origin: (f64, f64)) -> PlotArea {
        let (ox, oy) = origin;
        let (left, right, top, bottom) = MARGINS;
        let (panel_width, panel_height) = PANEL_SIZE;
        let xs: Vec<f64> = p
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.0))
            .collect();
        let mut ys: Vec<f64> = p
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .collect();
        for series in &p.series {
            if let Some(errors) = &series.yerr {
                for (q, e) in series.points.iter().zip(errors) {
                    if e.is_finite() {
                        ys.push(q.1 + e);
                        if !p.logy || q.1 - e > 0.0 {
                            ys.push(q.1 - e);
                        }
                    }
                }
            }
        }
        PlotArea {
            origin,
            x0: ox + left,
            y0: oy + top,
            x1: ox + panel_width - right,
            y1: oy + panel_height - bottom,
            x_axis: Axis::new(&xs, p.logx),
            y_axis: Axis::new(&ys, p.logy),
        }
    }

    /// Drawing x of data x (None off a log axis).
    fn px(&self, x: f64) -> Option<f64> {
        self.x_axis
            .map(x)
            .map(|u| self.x0 + u * (self.x1 - self.x0))
    }

    /// Drawing y of data y.
    fn py(&self, y: f64) -> Option<f64> {
        self.y_axis
            .map(y)
            .map(|u| self.y1 - u * (self.y1 - self.y0))
    }

    /// Title, box, grid lines with tick labels and the axis labels.
    fn frame(&self, s: &mut String, p: &Panel) {
        let (ox, oy) = self.origin;
        let (x0, y0, x1, y1) = (self.x0, self.y0, self.x1, self.y1);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="13" font-weight="bold">{}</text>"#,
            (x0 + x1) / 2.0,
            oy + 17.0,
            xml_escape(&p.title)
        );
        let _ = writeln!(
            s,
            r#"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            x1 - x0,
            y1 - y0
        );
        for (v, label) in self.x_axis.ticks() {
            if let Some(x) = self.px(v) {
                let _ = writeln!(
                    s,
                    r##"<line x1="{x:.1}" y1="{y1}" x2="{x:.1}" y2="{y0}" stroke="#ddd"/><text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"##,
                    y1 + 14.0,
                    xml_escape(&label)
                );
            }
        }
        for (v, label) in self.y_axis.ticks() {
            if let Some(y) = self.py(v) {
                let _ = writeln!(
                    s,
                    r##"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
                    x0 - 4.0,
                    y + 4.0,
                    xml_escape(&label)
                );
            }
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (x0 + x1) / 2.0,
            oy + PANEL_SIZE.1 - 10.0,
            xml_escape(&p.xlabel)
        );
        let _ = writeln!(
            s,
            r#"<text transform="translate({},{}) rotate(-90)" text-anchor="middle">{}</text>"#,
            ox + 14.0,
            (y0 + y1) / 2.0,
            xml_escape(&p.ylabel)
        );
    }

    /// Opens a group clipped to the plot area (closed by the caller).
    fn open_clip(&self, s: &mut String) {
        let (ox, oy) = (self.origin.0 as i64, self.origin.1 as i64);
        let _ = writeln!(
            s,
            r#"<clipPath id="c{ox}_{oy}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath><g clip-path="url(#c{ox}_{oy})">"#,
            self.x0,
            self.y0,
            self.x1 - self.x0,
            self.y1 - self.y0,
        );
    }

    /// One series: its line, error bars and markers.
    fn series(&self, s: &mut String, p: &Panel, series: &Series) {
        let colour = COLORS[series.color % COLORS.len()];
        let points: Vec<(f64, f64)> = series
            .points
            .iter()
            .filter_map(|q| Some((self.px(q.0)?, self.py(q.1)?)))
            .collect();
        let has_line = matches!(
            series.style,
            Style::Line | Style::LineMarkers | Style::Dashed
        );
        if has_line && points.len() >= 2 {
            let coordinates: Vec<String> = points
                .iter()
                .map(|(x, y)| format!("{x:.1},{y:.1}"))
                .collect();
            let dash = if series.style == Style::Dashed {
                r#" stroke-dasharray="6,4""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.5"{dash}/>"#,
                coordinates.join(" ")
            );
        }
        if let Some(errors) = &series.yerr {
            for (q, e) in series.points.iter().zip(errors) {
                if !e.is_finite() || *e <= 0.0 {
                    continue;
                }
                let low = if p.logy && q.1 - e <= 0.0 {
                    Some(self.y1)
                } else {
                    self.py(q.1 - e)
                };
                if let (Some(x), Some(a), Some(b)) = (self.px(q.0), low, self.py(q.1 + e)) {
                    let _ = writeln!(
                        s,
                        r#"<line x1="{x:.1}" y1="{a:.1}" x2="{x:.1}" y2="{b:.1}" stroke="{colour}"/>"#
                    );
                }
            }
        }
        if matches!(series.style, Style::Markers | Style::LineMarkers) {
            for (x, y) in &points {
                let _ = writeln!(
                    s,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.8" fill="{colour}"/>"#
                );
            }
        }
    }

    /// The labelled series, one line each, top right.
    fn legend(&self, s: &mut String, p: &Panel) {
        let x1 = self.x1;
        let mut line_y = self.y0 + 14.0;
        for series in p.series.iter().filter(|s| !s.label.is_empty()) {
            let colour = COLORS[series.color % COLORS.len()];
            let _ = writeln!(
                s,
                r#"<line x1="{}" y1="{:.1}" x2="{}" y2="{:.1}" stroke="{colour}" stroke-width="2"/><text x="{}" y="{:.1}">{}</text>"#,
                x1 - 150.0,
                line_y - 4.0,
                x1 - 132.0,
                line_y - 4.0,
                x1 - 128.0,
                line_y,
                xml_escape(&series.label)
            );
            line_y += 14.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_log_panel() {
        let p = Panel {
            title: "F(m) <test>".into(),
            xlabel: "m".into(),
            ylabel: "F".into(),
            logx: true,
            logy: true,
            series: vec![Series::new(
                "a",
                vec![(1e-3, 10.0), (1e-2, 1.0), (0.0, 5.0)],
                Style::LineMarkers,
                0,
            )
            .with_err(vec![1.0, 0.5, 0.1])],
        };
        let s = render(&[p], 1);
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert!(s.contains("&lt;test&gt;"));
        assert_eq!(s.matches("<circle").count(), 2);
    }
}
