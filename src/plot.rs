//! Pictures, PNG and SVG, with plotters: pure Rust, the font embedded (DejaVu Sans, its licence
//! in `assets/`), no system libraries.
//!
//! Two kinds of chart serve every picture: lines against a shared x (optionally log y), and a
//! scatter with some points highlighted. Each is written as `NAME.png` and `NAME.svg`.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid font"));
    });
}

/// Why a picture could not be written (an I/O failure).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    pub path: PathBuf,
    pub message: String,
}

/// One named line (or group of points).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// A chart of lines over one x axis.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Logarithmic x and y (only positive values are drawn on a log axis).
    pub log_x: bool,
    pub log_y: bool,
    /// Vertical bars (x, low, high) drawn in the colour of series `i`: confidence intervals.
    pub bars: Vec<(usize, f64, f64, f64)>,
}

/// A scatter of groups of points; the groups flagged `true` are drawn larger and on top.
#[derive(Debug, Clone, PartialEq)]
pub struct Scatter {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub groups: Vec<(Series, bool)>,
    pub log_x: bool,
    pub log_y: bool,
}

const SIZE: (u32, u32) = (1000, 640);

/// Tick labels: plain for moderate numbers, scientific for large and small ones.
fn tick(v: &f64) -> String {
    let a = v.abs();
    // A tick at zero computed as a sum of steps lands a few ulps off it.
    if a < 1e-14 {
        return "0".into();
    }
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn colour(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// The range of `values`, widened a little (and away from zero for a log axis).
fn range(values: impl Iterator<Item = f64>, log: bool) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { 1.0..10.0 } else { 0.0..1.0 };
    }
    if log {
        if hi <= lo {
            return lo / 2.0..hi * 2.0;
        }
        let f = (hi / lo).powf(0.05);
        lo / f..hi * f
    } else {
        let pad = if hi > lo {
            (hi - lo) * 0.05
        } else {
            lo.abs().max(1.0) * 0.05
        };
        lo - pad..hi + pad
    }
}

/// Draws `$body` on a PNG and an SVG backend in turn: `dir/NAME.png` and `dir/NAME.svg`.
macro_rules! on_both_backends {
    ($dir:expr, $name:expr, |$root:ident| $body:expr) => {{
        register_font();
        let mut written = Vec::new();
        let png = $dir.join(format!("{}.png", $name));
        {
            let $root = BitMapBackend::new(&png, SIZE).into_drawing_area();
            let r: Result<(), String> = $body;
            r.and_then(|_| $root.present().map_err(|e| e.to_string()))
                .map_err(|message| PlotError {
                    path: png.clone(),
                    message,
                })?;
        }
        written.push(png);
        let svg = $dir.join(format!("{}.svg", $name));
        {
            let $root = SVGBackend::new(&svg, SIZE).into_drawing_area();
            let r: Result<(), String> = $body;
            r.and_then(|_| $root.present().map_err(|e| e.to_string()))
                .map_err(|message| PlotError {
                    path: svg.clone(),
                    message,
                })?;
        }
        written.push(svg);
        Ok(written)
    }};
}

/// Calls `$chart.draw(&$root, x, y)` with x and y linear or logarithmic as the chart asks.
macro_rules! with_scales {
    ($chart:expr, $root:expr, $xs:expr, $ys:expr) => {
        match ($chart.log_x, $chart.log_y) {
            (true, true) => $chart.draw(&$root, $xs.clone().log_scale(), $ys.clone().log_scale()),
            (true, false) => $chart.draw(&$root, $xs.clone().log_scale(), $ys.clone()),
            (false, true) => $chart.draw(&$root, $xs.clone(), $ys.clone().log_scale()),
            (false, false) => $chart.draw(&$root, $xs.clone(), $ys.clone()),
        }
    };
}

/// A chart over x and y coordinates given as plotters coordinate specs.
type Chart<'a, DB, X, Y> = ChartContext<
    'a,
    DB,
    Cartesian2d<<X as AsRangedCoord>::CoordDescType, <Y as AsRangedCoord>::CoordDescType>,
>;

/// A white chart with its title, labelled axes and grid: what every picture starts from.
fn axes<'a, DB, X, Y>(
    root: &'a DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: X,
    ys: Y,
) -> Result<Chart<'a, DB, X, Y>, String>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(100)
        .build_cartesian_2d(xs, ys)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_labels(8)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(e)?;
    Ok(chart)
}

/// The legend box of a chart's labelled series.
fn legend<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
}

impl LineChart {
    /// Writes the chart as `dir/NAME.png` and `dir/NAME.svg`.
    pub fn write(&self, dir: &Path, name: &str) -> Result<Vec<PathBuf>, PlotError> {
        let xs = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
            self.log_x,
        );
        let ys = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .chain(self.bars.iter().flat_map(|b| [b.2, b.3])),
            self.log_y,
        );
        on_both_backends!(dir, name, |root| { with_scales!(self, root, xs, ys) })
    }

    fn draw<DB: DrawingBackend, X, Y>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        xs: X,
        ys: Y,
    ) -> Result<(), String>
    where
        X: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y: AsRangedCoord<Value = f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let mut chart = axes(root, &self.title, &self.x_label, &self.y_label, xs, ys)?;
        for (i, s) in self.series.iter().enumerate() {
            let c = colour(i);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| {
                    p.0.is_finite()
                        && p.1.is_finite()
                        && (!self.log_x || p.0 > 0.0)
                        && (!self.log_y || p.1 > 0.0)
                })
                .collect();
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(e)?
                .label(&s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
        }
        for &(i, x, lo, hi) in &self.bars {
            if self.log_y && lo <= 0.0 {
                continue;
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, lo), (x, hi)],
                    colour(i).stroke_width(2),
                )))
                .map_err(e)?;
        }
        if self.series.len() > 1 {
            legend(&mut chart).map_err(e)?;
        }
        Ok(())
    }
}

impl Scatter {
    /// Writes the chart as `dir/NAME.png` and `dir/NAME.svg`.
    pub fn write(&self, dir: &Path, name: &str) -> Result<Vec<PathBuf>, PlotError> {
        let all = || self.groups.iter().flat_map(|(s, _)| s.points.iter());
        let xs = range(all().map(|p| p.0), self.log_x);
        let ys = range(all().map(|p| p.1), self.log_y);
        on_both_backends!(dir, name, |root| { with_scales!(self, root, xs, ys) })
    }

    fn draw<DB: DrawingBackend, X, Y>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        xs: X,
        ys: Y,
    ) -> Result<(), String>
    where
        X: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y: AsRangedCoord<Value = f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let mut chart = axes(root, &self.title, &self.x_label, &self.y_label, xs, ys)?;
        // Plain groups first, highlighted ones on top.
        let mut order: Vec<usize> = (0..self.groups.len()).collect();
        order.sort_by_key(|&i| self.groups[i].1);
        for i in order {
            let (s, highlight) = &self.groups[i];
            let c = colour(i);
            let size = if *highlight { 7 } else { 4 };
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| {
                    p.0.is_finite()
                        && p.1.is_finite()
                        && (!self.log_x || p.0 > 0.0)
                        && (!self.log_y || p.1 > 0.0)
                })
                .collect();
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, size, c.filled())))
                .map_err(e)?
                .label(&s.name)
                .legend(move |(x, y)| Circle::new((x + 10, y), size, c.filled()));
        }
        legend(&mut chart).map_err(e)?;
        Ok(())
    }
}

/// `simulate --plot`: cumulative heat per mount and in all (the paper's Fig. 8, log y), the
/// heat flux against time (Fig. 9), and the partial coherences against frequency (Fig. 10).
pub fn job_pictures(
    dir: &Path,
    name: &str,
    r: &crate::job::JobResult,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    if let Some(c) = &r.curves {
        let mut series: Vec<Series> = (0..4)
            .map(|i| Series {
                name: format!("mount {}", i + 1),
                points: c
                    .t_s
                    .iter()
                    .zip(&c.heat_by_mount_j)
                    .map(|(t, h)| (*t, h[i]))
                    .collect(),
            })
            .collect();
        series.push(Series {
            name: "all four".into(),
            points: c
                .t_s
                .iter()
                .zip(&c.heat_by_mount_j)
                .map(|(t, h)| (*t, h.iter().sum()))
                .collect(),
        });
        let heat = LineChart {
            title: format!("{name}: heat dissipated in the mounts"),
            x_label: "time (s)".into(),
            y_label: "heat A_d(t) (J)".into(),
            series,
            log_x: false,
            log_y: true,
            bars: Vec::new(),
        };
        written.extend(heat.write(dir, "heat")?);
        let flux = LineChart {
            title: format!("{name}: heat flux P(t)"),
            x_label: "time (s)".into(),
            y_label: "heat flux P (W)".into(),
            series: vec![Series {
                name: "P".into(),
                points: c
                    .t_s
                    .iter()
                    .copied()
                    .zip(c.flux_w.iter().copied())
                    .collect(),
            }],
            log_x: false,
            log_y: false,
            bars: Vec::new(),
        };
        written.extend(flux.write(dir, "flux")?);
    }
    if let Some((freqs, cond)) = &r.spectra {
        // Bins averaged in bands of equal width on a log axis, so eight functions stay legible.
        let bands = log_bands(freqs.len(), 120);
        let series = crate::spectral::INPUTS
            .iter()
            .enumerate()
            .map(|(i, input)| Series {
                name: (*input).to_string(),
                points: bands
                    .iter()
                    .filter_map(|b| {
                        let vals: Vec<f64> = b
                            .clone()
                            .map(|k| cond.partial[i][k])
                            .filter(|g| g.is_finite())
                            .collect();
                        (!vals.is_empty()).then(|| {
                            let f = freqs[b.start..b.end].iter().sum::<f64>() / b.len() as f64;
                            (f, vals.iter().sum::<f64>() / vals.len() as f64)
                        })
                    })
                    .collect(),
            })
            .collect();
        let chart = LineChart {
            title: format!("{name}: partial coherence of the heat flux with each input"),
            x_label: "frequency (Hz)".into(),
            y_label: "partial coherence γ², band mean".into(),
            series,
            log_x: true,
            log_y: false,
            bars: Vec::new(),
        };
        written.extend(chart.write(dir, "coherence")?);
    }
    Ok(written)
}

/// `rank --plot`: mean heat with its 95 % CI against each swept parameter, one line per
/// setting of the others when there are at most eight (else the best design's setting), and
/// the Pareto scatter of heat against transmitted force.
pub fn rank_pictures(
    dir: &Path,
    _name: &str,
    r: &crate::rank::Ranking,
    _limits: &crate::rank::Limits,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let metric = r.by.as_str();
    for (p, key) in r.param_keys.iter().enumerate() {
        // Designs grouped by the values of the other parameters.
        let mut groups: Vec<(Vec<f64>, Vec<&crate::rank::DesignRank>)> = Vec::new();
        for d in r.designs.iter().filter(|d| d.stats.contains_key(metric)) {
            let others: Vec<f64> = d
                .params
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != p)
                .map(|(_, (_, v))| *v)
                .collect();
            match groups.iter_mut().find(|(o, _)| *o == others) {
                Some((_, g)) => g.push(d),
                None => groups.push((others, vec![d])),
            }
        }
        if groups.len() > 8 {
            let best: Vec<f64> = r.designs[0]
                .params
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != p)
                .map(|(_, (_, v))| *v)
                .collect();
            groups.retain(|(o, _)| *o == best);
        }
        let mut series = Vec::new();
        let mut bars = Vec::new();
        for (i, (others, designs)) in groups.iter().enumerate() {
            let mut points: Vec<(f64, f64)> = designs
                .iter()
                .map(|d| (d.params[p].1, d.stats[metric].mean))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            for d in designs {
                if let Some((lo, hi)) = d.stats[metric].ci95 {
                    bars.push((i, d.params[p].1, lo, hi));
                }
            }
            let label: Vec<String> = r
                .param_keys
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != p)
                .zip(others)
                .map(|((_, k), v)| format!("{k} = {v}"))
                .collect();
            series.push(Series {
                name: if label.is_empty() {
                    metric.to_string()
                } else {
                    label.join(", ")
                },
                points,
            });
        }
        let values: Vec<f64> = series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .collect();
        let spread = values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            / values.iter().copied().fold(f64::INFINITY, f64::min);
        let log_x = {
            let xs: Vec<f64> = series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0))
                .collect();
            let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
            lo > 0.0 && xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) / lo > 50.0
        };
        let chart = LineChart {
            title: format!("mean {metric} against {key} (bars: 95 % CI)"),
            log_x,
            x_label: match crate::model::keys::unit(key) {
                "" => key.clone(),
                u => format!("{key} ({u})"),
            },
            y_label: format!("mean {metric} ({})", crate::rank::unit(metric)),
            series,
            log_y: spread > 100.0,
            bars,
        };
        written.extend(chart.write(dir, &format!("by_{}", key.replace('.', "_")))?);
    }
    if let Some(sc) = &r.scenarios {
        written.extend(scenario_chart(r, sc).write(dir, "by_scenario")?);
    }
    let point = |d: &crate::rank::DesignRank| {
        Some((
            d.stats.get("force_rms_n")?.mean,
            d.stats.get("heat_j")?.mean,
        ))
    };
    let front: Vec<(f64, f64)> = r
        .designs
        .iter()
        .filter(|d| d.pareto)
        .filter_map(point)
        .collect();
    let rest: Vec<(f64, f64)> = r
        .designs
        .iter()
        .filter(|d| !d.pareto)
        .filter_map(point)
        .collect();
    let scatter = Scatter {
        title: "designs: heat against transmitted force".into(),
        x_label: "transmitted force RMS (N)".into(),
        y_label: "mean heat_j (J)".into(),
        groups: vec![
            (
                Series {
                    name: "other designs".into(),
                    points: rest,
                },
                false,
            ),
            (
                Series {
                    name: "Pareto front (heat, force, deformation)".into(),
                    points: front,
                },
                true,
            ),
        ],
        log_x: true,
        log_y: true,
    };
    written.extend(scatter.write(dir, "pareto")?);
    Ok(written)
}

/// How many designs the scenario chart draws.
const SCENARIO_LINES: usize = 8;

/// `rank --plot` with scenarios: the mean `by` of each of the top designs in each scenario
/// (95 % CI bars), one line per design across the scenarios, in plan order; x is the scenario
/// key's value when there is one key, else the scenario's position.
fn scenario_chart(r: &crate::rank::Ranking, sc: &crate::rank::ScenarioSetup) -> LineChart {
    let metric = r.by.as_str();
    let one_key = sc.keys.len() == 1;
    let x_of = |i: usize| {
        if one_key {
            sc.scenarios[i][0].1
        } else {
            (i + 1) as f64
        }
    };
    let mut series = Vec::new();
    let mut bars = Vec::new();
    for d in r
        .designs
        .iter()
        .filter(|d| d.stats.contains_key(metric))
        .take(SCENARIO_LINES)
    {
        let line = series.len();
        let mut points = Vec::new();
        for s in &d.scenarios {
            let Some(st) = s.stats.get(metric) else {
                continue;
            };
            points.push((x_of(s.index), st.mean));
            if let Some((lo, hi)) = st.ci95 {
                bars.push((line, x_of(s.index), lo, hi));
            }
        }
        // Four significant digits: 1960.6121493043952 → 1961.
        let short = |v: f64| format!("{v:.3e}").parse::<f64>().unwrap_or(v);
        let params: Vec<String> = d
            .params
            .iter()
            .map(|(k, v)| format!("{k} = {}", short(*v)))
            .collect();
        series.push(Series {
            name: format!(
                "#{} {}{}",
                d.rank,
                params.join(", "),
                if d.feasible { "" } else { " (infeasible)" }
            ),
            points,
        });
    }
    let values: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| *v > 0.0)
        .collect();
    let spread = values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        / values.iter().copied().fold(f64::INFINITY, f64::min);
    let x_label = if one_key {
        match crate::model::keys::unit(&sc.keys[0]) {
            "" => sc.keys[0].clone(),
            u => format!("{} ({u})", sc.keys[0]),
        }
    } else {
        format!("scenario ({} in plan order)", sc.keys.join(", "))
    };
    let xs: Vec<f64> = (0..sc.scenarios.len()).map(x_of).collect();
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    LineChart {
        title: format!(
            "{metric} of the top designs in each scenario (ranked by {}; bars: 95 % CI)",
            match sc.aggregate {
                crate::rank::Aggregate::Mean => "the mean over them",
                crate::rank::Aggregate::Weighted => "the weighted mean",
                crate::rank::Aggregate::Worst => "the worst of them",
            }
        ),
        x_label,
        y_label: format!("mean {metric} ({})", crate::rank::unit(metric)),
        series,
        log_x: one_key
            && lo > 0.0
            && xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) / lo > 50.0,
        log_y: spread > 100.0,
        bars,
    }
}

/// Bins 1 … n−1 grouped into about `count` bands of equal width in log frequency (each at
/// least one bin).
fn log_bands(n: usize, count: usize) -> Vec<Range<usize>> {
    let mut bands = Vec::new();
    let mut start = 1;
    let ratio = (n.max(2) as f64).powf(1.0 / count as f64);
    let mut edge = 1.0f64;
    while start < n {
        edge *= ratio;
        let end = (edge.ceil() as usize).clamp(start + 1, n);
        bands.push(start..end);
        start = end;
    }
    bands
}

/// Bars by category: one group per category, one bar per series, each with an interval.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    /// (name, per category: value and interval (low, high)).
    pub series: Vec<(String, Vec<Bar>)>,
}

/// A bar's height and, when known, its interval (low, high).
pub type Bar = (f64, Option<(f64, f64)>);

impl BarChart {
    /// Writes the chart as `dir/NAME.png` and `dir/NAME.svg`.
    pub fn write(&self, dir: &Path, name: &str) -> Result<Vec<PathBuf>, PlotError> {
        let values = self.series.iter().flat_map(|(_, v)| {
            v.iter()
                .flat_map(|(x, i)| [Some(*x), i.map(|i| i.0), i.map(|i| i.1)])
                .flatten()
        });
        let ys = range(values.chain([0.0]), false);
        on_both_backends!(dir, name, |root| self.draw(&root, ys.clone()))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        ys: Range<f64>,
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let n = self.categories.len();
        let label = |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n {
                self.categories[i as usize].clone()
            } else {
                String::new()
            }
        };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(if self.categories.iter().any(|c| c.len() > 14) {
                90
            } else {
                50
            })
            .y_label_area_size(100)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), ys)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n.max(1))
            .x_label_formatter(&label)
            .x_label_style(("sans-serif", 13))
            .y_label_formatter(&tick)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(e)?;
        let groups = self.series.len().max(1) as f64;
        let width = 0.8 / groups;
        for (s, (name, values)) in self.series.iter().enumerate() {
            let c = colour(s);
            let left = |i: usize| i as f64 - 0.4 + s as f64 * width;
            chart
                .draw_series(values.iter().enumerate().map(|(i, (v, _))| {
                    Rectangle::new(
                        [(left(i) + 0.05 * width, 0.0), (left(i) + 0.95 * width, *v)],
                        c.filled(),
                    )
                }))
                .map_err(e)?
                .label(name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled()));
            chart
                .draw_series(values.iter().enumerate().filter_map(|(i, (_, ci))| {
                    let (lo, hi) = (*ci)?;
                    let x = left(i) + 0.5 * width;
                    Some(PathElement::new(
                        vec![(x, lo), (x, hi)],
                        BLACK.stroke_width(2),
                    ))
                }))
                .map_err(e)?;
        }
        legend(&mut chart).map_err(e)?;
        Ok(())
    }
}

/// `sensitivity --plot`: per metric, S1 and ST of every factor with their 95 % intervals
/// (`sobol-METRIC`), or Morris's μ* against σ (`morris-METRIC`).
pub fn sensitivity_pictures(
    dir: &Path,
    sweep: &str,
    r: &crate::sensitivity::Report,
) -> Result<Vec<PathBuf>, PlotError> {
    use crate::sensitivity::Indices;
    let mut written = Vec::new();
    for m in &r.metrics {
        match &m.indices {
            Indices::Sobol { indices: ix, .. } => {
                let with = |v: &[f64], i: &[[f64; 2]]| -> Vec<Bar> {
                    v.iter()
                        .zip(i)
                        .map(|(v, i)| (*v, Some((i[0], i[1]))))
                        .collect()
                };
                let chart = BarChart {
                    title: format!(
                        "{sweep}: Sobol' indices of {} ({} base points)",
                        quantity(&m.metric),
                        m.used
                    ),
                    y_label: "share of the variance".into(),
                    categories: r.factors.clone(),
                    series: vec![
                        ("first order S1".into(), with(&ix.s1, &ix.s1_interval)),
                        ("total order ST".into(), with(&ix.st, &ix.st_interval)),
                    ],
                };
                written.extend(chart.write(dir, &format!("sobol-{}", m.metric))?);
            }
            Indices::Morris(ix) => {
                let chart = Scatter {
                    title: format!(
                        "{sweep}: Morris screening of {} ({} trajectories)",
                        quantity(&m.metric),
                        m.used
                    ),
                    x_label: format!("μ* (mean |elementary effect|, {})", unit_of(&m.metric)),
                    y_label: format!("σ (spread of the effects, {})", unit_of(&m.metric)),
                    groups: r
                        .factors
                        .iter()
                        .enumerate()
                        .map(|(j, f)| {
                            (
                                Series {
                                    name: f.clone(),
                                    points: vec![(ix.mu_star[j], ix.sigma[j])],
                                },
                                true,
                            )
                        })
                        .collect(),
                    log_x: false,
                    log_y: false,
                };
                written.extend(chart.write(dir, &format!("morris-{}", m.metric))?);
            }
        }
    }
    Ok(written)
}

/// A result column's quantity in words with its unit: `heat_j` → "heat (J)".
fn quantity(column: &str) -> String {
    match crate::sweep::result_column(column) {
        Some(c) if !c.unit.is_empty() => format!("{} ({})", words(column), c.unit),
        _ => words(column),
    }
}

fn unit_of(column: &str) -> &'static str {
    crate::sweep::result_column(column).map_or("", |c| c.unit)
}

/// `heat_mount1_j` → "heat mount1": the name without its unit suffix.
fn words(column: &str) -> String {
    let stem = ["_j", "_w", "_hz", "_m", "_n", "_k"]
        .iter()
        .find_map(|s| column.strip_suffix(s))
        .unwrap_or(column);
    stem.replace('_', " ")
}
