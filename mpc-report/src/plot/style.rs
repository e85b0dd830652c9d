//! The one look of every chart (the dashboard's panels, the latency histogram, the scaling
//! chart): palette, fonts, grid and legend, so that a change of style is made once.

use plotters::chart::{MeshStyle, SeriesLabelPosition, SeriesLabelStyle};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::CoordTranslate;
use plotters::element::PathElement;
use plotters::prelude::*;

/// The family every text is drawn in (DejaVu Sans, registered by the renderer).
pub(super) const FONT: &str = "sans-serif";

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// What needs attention: failed cycles, the P95 line.
pub(super) const ALERT: RGBColor = RGBColor(214, 39, 40);

/// The `i`-th series colour (the palette repeats).
pub(super) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A darker shade of a palette colour, for the reference drawn over its state.
pub(super) fn darker(c: RGBColor) -> RGBColor {
    let d = |v: u8| (f64::from(v) * 0.55) as u8;
    RGBColor(d(c.0), d(c.1), d(c.2))
}

/// A chart's or a figure's title: bold, `size` px.
pub(super) fn title_font(size: u32) -> FontDesc<'static> {
    (FONT, size).into_font().style(FontStyle::Bold)
}

/// The axes' labels and descriptions and the faint grid of every chart; the caller adds the
/// descriptions and draws.
pub(super) fn mesh<'m, 'a, 'b, X: Ranged, Y: Ranged, DB: DrawingBackend>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
}

/// The legend box of every chart at `position`; the caller may override and draws.
pub(super) fn legend<'m, 'a, 'b, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    labels: &'m mut SeriesLabelStyle<'a, 'b, DB, CT>,
    position: SeriesLabelPosition,
) -> &'m mut SeriesLabelStyle<'a, 'b, DB, CT> {
    labels
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, 15))
}

/// The legend key of a line series: a short stroke in its style.
pub(super) fn line_key(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style)
}
