//! Two back ends behind one drawing interface: an SVG writer and a raster
//! (tiny-skia) pixmap. Every picture is drawn once, against [`Canvas`], and
//! the same calls produce the SVG and the PNG, so the two never disagree.
//!
//! Text in the raster uses embedded-graphics' built-in bitmap fonts: no
//! system font is read, so the bytes are the same on every machine.

use std::fmt::Write as _;

use embedded_graphics::Drawable;
use embedded_graphics::mono_font::{MonoFont, MonoTextStyle, ascii};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::{DrawTarget, OriginDimensions, Pixel, Point, RgbColor, Size};
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};
use tiny_skia::{
    FillRule, LineCap, LineJoin, Mask, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform,
};

use super::PlotError;

/// An sRGB colour with alpha (255 = opaque).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rgba(pub u8, pub u8, pub u8, pub u8);

impl Rgba {
    /// An opaque colour.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self(r, g, b, 255)
    }
    /// The same colour with alpha `a`.
    pub const fn alpha(self, a: u8) -> Self {
        Self(self.0, self.1, self.2, a)
    }
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// A point in pixels, y down.
pub type Px = (f32, f32);

/// Text sizes (the raster's bitmap fonts: 6×10, 7×13, 10×20 pixels a glyph).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextSize {
    /// Tick labels.
    Small,
    /// Labels, legend.
    Normal,
    /// Titles.
    Large,
}

impl TextSize {
    fn font(self) -> &'static MonoFont<'static> {
        match self {
            TextSize::Small => &ascii::FONT_6X10,
            TextSize::Normal => &ascii::FONT_7X13,
            TextSize::Large => &ascii::FONT_10X20,
        }
    }
    /// Width of one glyph, pixels.
    pub fn advance(self) -> f32 {
        self.font().character_size.width as f32
    }
    /// SVG font size matching the bitmap font's cell height.
    fn svg_px(self) -> u32 {
        match self {
            TextSize::Small => 10,
            TextSize::Normal => 12,
            TextSize::Large => 18,
        }
    }
}

/// Horizontal anchor of a text; the text is centred vertically on its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Left end at the point.
    Start,
    /// Centre at the point.
    Middle,
    /// Right end at the point.
    End,
}

/// A line style.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Colour.
    pub color: Rgba,
    /// Width, pixels.
    pub width: f32,
    /// Dashed (4 on, 3 off, times the width).
    pub dashed: bool,
}

impl Line {
    /// A solid line.
    pub const fn solid(color: Rgba, width: f32) -> Self {
        Self {
            color,
            width,
            dashed: false,
        }
    }
    /// A dashed line.
    pub const fn dashed(color: Rgba, width: f32) -> Self {
        Self {
            color,
            width,
            dashed: true,
        }
    }
}

/// What a picture is drawn on.
pub trait Canvas {
    /// Width and height, pixels.
    fn size(&self) -> (u32, u32);
    /// A filled polygon, optionally outlined.
    fn polygon(&mut self, pts: &[Px], fill: Rgba, outline: Option<Line>);
    /// An open polyline.
    fn polyline(&mut self, pts: &[Px], line: Line);
    /// A filled circle.
    fn circle(&mut self, c: Px, r: f32, fill: Rgba);
    /// One line of ASCII text.
    fn text(&mut self, at: Px, s: &str, size: TextSize, anchor: Anchor, color: Rgba);
    /// Opens a named group (SVG `<g id>`; nothing in a raster).
    fn begin(&mut self, _id: &str) {}
    /// Closes the last group.
    fn end(&mut self) {}
    /// Clips what follows to the rectangle `[x, y, w, h]`, or with `None`
    /// ends the clipping (clips do not nest).
    fn clip(&mut self, rect: Option<[f32; 4]>);

    /// A filled axis-aligned rectangle.
    fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, fill: Rgba, outline: Option<Line>) {
        self.polygon(
            &[(x, y), (x + w, y), (x + w, y + h), (x, y + h)],
            fill,
            outline,
        );
    }
    /// A straight segment.
    fn segment(&mut self, a: Px, b: Px, line: Line) {
        self.polyline(&[a, b], line);
    }
}

/// Writes an SVG document; [`Svg::finish`] gives its text.
pub struct Svg {
    w: u32,
    h: u32,
    body: String,
    clips: usize,
    clipped: bool,
}

/// Pixel coordinates with 0.1 px resolution, `-0` printed as `0` (so the
/// bytes only depend on the drawing).
fn c(x: f32) -> String {
    let r = (x * 10.0).round() / 10.0;
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

fn points(pts: &[Px]) -> String {
    let mut s = String::with_capacity(pts.len() * 12);
    for (i, p) in pts.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{},{}", c(p.0), c(p.1));
    }
    s
}

fn paint_attrs(kind: &str, color: Rgba) -> String {
    if color.3 == 255 {
        format!("{kind}=\"{}\"", color.hex())
    } else {
        format!(
            "{kind}=\"{}\" {kind}-opacity=\"{:.3}\"",
            color.hex(),
            f32::from(color.3) / 255.0
        )
    }
}

fn stroke_attrs(l: &Line) -> String {
    let mut s = format!(
        "{} stroke-width=\"{}\" stroke-linecap=\"round\" stroke-linejoin=\"round\"",
        paint_attrs("stroke", l.color),
        c(l.width)
    );
    if l.dashed {
        let _ = write!(
            s,
            " stroke-dasharray=\"{},{}\"",
            c(4.0 * l.width),
            c(3.0 * l.width)
        );
    }
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Svg {
    /// An empty `w`×`h` document with a white background.
    pub fn new(w: u32, h: u32) -> Self {
        let mut s = Self {
            w,
            h,
            body: String::new(),
            clips: 0,
            clipped: false,
        };
        s.rect(0.0, 0.0, w as f32, h as f32, BACKGROUND, None);
        s
    }
    /// The document's text.
    pub fn finish(self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans Mono, monospace\">\n{}</svg>\n",
            self.body,
            w = self.w,
            h = self.h
        )
    }
}

/// The background of every picture.
pub const BACKGROUND: Rgba = Rgba::rgb(255, 255, 255);

impl Canvas for Svg {
    fn size(&self) -> (u32, u32) {
        (self.w, self.h)
    }
    fn polygon(&mut self, pts: &[Px], fill: Rgba, outline: Option<Line>) {
        if pts.len() < 3 {
            return;
        }
        let stroke = outline.map_or(String::new(), |l| format!(" {}", stroke_attrs(&l)));
        let _ = writeln!(
            self.body,
            "<polygon points=\"{}\" {}{stroke}/>",
            points(pts),
            paint_attrs("fill", fill)
        );
    }
    fn polyline(&mut self, pts: &[Px], line: Line) {
        if pts.len() < 2 {
            return;
        }
        let _ = writeln!(
            self.body,
            "<polyline points=\"{}\" fill=\"none\" {}/>",
            points(pts),
            stroke_attrs(&line)
        );
    }
    fn circle(&mut self, p: Px, r: f32, fill: Rgba) {
        let _ = writeln!(
            self.body,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {}/>",
            c(p.0),
            c(p.1),
            c(r),
            paint_attrs("fill", fill)
        );
    }
    fn text(&mut self, at: Px, s: &str, size: TextSize, anchor: Anchor, color: Rgba) {
        let a = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{a}\" dominant-baseline=\"central\" {}>{}</text>",
            c(at.0),
            c(at.1),
            size.svg_px(),
            paint_attrs("fill", color),
            escape(s)
        );
    }
    fn begin(&mut self, id: &str) {
        let _ = writeln!(self.body, "<g id=\"{}\">", escape(id));
    }
    fn clip(&mut self, rect: Option<[f32; 4]>) {
        if self.clipped {
            self.body.push_str("</g>\n");
            self.clipped = false;
        }
        if let Some([x, y, w, h]) = rect {
            self.clips += 1;
            let _ = writeln!(
                self.body,
                "<clipPath id=\"clip{n}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath><g clip-path=\"url(#clip{n})\">",
                c(x),
                c(y),
                c(w),
                c(h),
                n = self.clips
            );
            self.clipped = true;
        }
    }
    fn end(&mut self) {
        self.body.push_str("</g>\n");
    }
}

/// A raster picture (tiny-skia), encoded by [`Raster::png`].
pub struct Raster {
    pm: Pixmap,
    aa: bool,
    mask: Option<Mask>,
    clip: Option<[f32; 4]>,
}

impl Raster {
    /// A `w`×`h` white picture; `anti_alias` off gives only the colours
    /// drawn (for the GIF's exact palette).
    pub fn new(w: u32, h: u32, anti_alias: bool) -> Result<Self, PlotError> {
        let mut pm = Pixmap::new(w, h).ok_or(PlotError::Picture {
            width: w,
            height: h,
        })?;
        pm.fill(tiny_skia::Color::from_rgba8(
            BACKGROUND.0,
            BACKGROUND.1,
            BACKGROUND.2,
            255,
        ));
        Ok(Self {
            pm,
            aa: anti_alias,
            mask: None,
            clip: None,
        })
    }
    /// The PNG file's bytes.
    pub fn png(&self) -> Result<Vec<u8>, PlotError> {
        self.pm.encode_png().map_err(|e| PlotError::Encode {
            format: "PNG",
            message: e.to_string(),
        })
    }
    /// The pixels, RGBA, row by row (every pixel is opaque).
    pub fn rgba(&self) -> Vec<u8> {
        // The background is opaque, so premultiplied equals straight alpha.
        self.pm.data().to_vec()
    }
    fn paint(&self, col: Rgba) -> Paint<'static> {
        let mut p = Paint::default();
        p.set_color_rgba8(col.0, col.1, col.2, col.3);
        p.anti_alias = self.aa;
        p
    }
    fn stroke_path(&mut self, path: &tiny_skia::Path, l: &Line) {
        let mut st = Stroke {
            width: l.width,
            line_cap: LineCap::Round,
            line_join: LineJoin::Round,
            ..Stroke::default()
        };
        if l.dashed {
            st.dash = StrokeDash::new(vec![4.0 * l.width, 3.0 * l.width], 0.0);
        }
        let paint = self.paint(l.color);
        self.pm
            .stroke_path(path, &paint, &st, Transform::identity(), self.mask.as_ref());
    }
}

fn path_of(pts: &[Px], close: bool) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    let mut it = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
    let first = it.next()?;
    pb.move_to(first.0, first.1);
    for p in it {
        pb.line_to(p.0, p.1);
    }
    if close {
        pb.close();
    }
    pb.finish()
}

struct Target<'a>(&'a mut Pixmap, [i32; 4]);

impl OriginDimensions for Target<'_> {
    fn size(&self) -> Size {
        Size::new(self.0.width(), self.0.height())
    }
}

impl DrawTarget for Target<'_> {
    type Color = Rgb888;
    type Error = std::convert::Infallible;
    fn draw_iter<I: IntoIterator<Item = Pixel<Rgb888>>>(
        &mut self,
        pixels: I,
    ) -> Result<(), Self::Error> {
        let w = self.0.width() as i32;
        let [x0, y0, x1, y1] = self.1;
        let data = self.0.pixels_mut();
        for Pixel(p, col) in pixels {
            let inside = p.x >= x0 && p.y >= y0 && p.x < x1 && p.y < y1;
            if let (true, Some(px)) = (
                inside,
                tiny_skia::PremultipliedColorU8::from_rgba(col.r(), col.g(), col.b(), 255),
            ) {
                data[(p.y * w + p.x) as usize] = px;
            }
        }
        Ok(())
    }
}

impl Canvas for Raster {
    fn size(&self) -> (u32, u32) {
        (self.pm.width(), self.pm.height())
    }
    fn clip(&mut self, rect: Option<[f32; 4]>) {
        self.clip = rect;
        self.mask = rect.and_then(|[x, y, w, h]| {
            let mut m = Mask::new(self.pm.width(), self.pm.height())?;
            let r = tiny_skia::Rect::from_xywh(x, y, w, h)?;
            m.fill_path(
                &PathBuilder::from_rect(r),
                FillRule::Winding,
                false,
                Transform::identity(),
            );
            Some(m)
        });
    }
    fn polygon(&mut self, pts: &[Px], fill: Rgba, outline: Option<Line>) {
        if pts.len() < 3 {
            return;
        }
        if let Some(path) = path_of(pts, true) {
            let paint = self.paint(fill);
            self.pm.fill_path(
                &path,
                &paint,
                FillRule::Winding,
                Transform::identity(),
                self.mask.as_ref(),
            );
            if let Some(l) = outline {
                self.stroke_path(&path, &l);
            }
        }
    }
    fn polyline(&mut self, pts: &[Px], line: Line) {
        if let Some(path) = path_of(pts, false) {
            self.stroke_path(&path, &line);
        }
    }
    fn circle(&mut self, p: Px, r: f32, fill: Rgba) {
        if let Some(path) = PathBuilder::from_circle(p.0, p.1, r) {
            let paint = self.paint(fill);
            self.pm.fill_path(
                &path,
                &paint,
                FillRule::Winding,
                Transform::identity(),
                self.mask.as_ref(),
            );
        }
    }
    fn text(&mut self, at: Px, s: &str, size: TextSize, anchor: Anchor, color: Rgba) {
        let style = MonoTextStyle::new(size.font(), Rgb888::new(color.0, color.1, color.2));
        let align = match anchor {
            Anchor::Start => Alignment::Left,
            Anchor::Middle => Alignment::Center,
            Anchor::End => Alignment::Right,
        };
        let ts = TextStyleBuilder::new()
            .alignment(align)
            .baseline(Baseline::Middle)
            .build();
        let p = Point::new(at.0.round() as i32, at.1.round() as i32);
        let (w, h) = (self.pm.width() as i32, self.pm.height() as i32);
        let bounds = match self.clip {
            Some([x, y, cw, ch]) => [
                (x.floor() as i32).max(0),
                (y.floor() as i32).max(0),
                ((x + cw).ceil() as i32).min(w),
                ((y + ch).ceil() as i32).min(h),
            ],
            None => [0, 0, w, h],
        };
        let _ = Text::with_text_style(s, p, style, ts).draw(&mut Target(&mut self.pm, bounds));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_coordinates_are_rounded_and_text_escaped() {
        let mut s = Svg::new(20, 10);
        s.polyline(
            &[(-0.01, 1.26), (3.0, 4.04)],
            Line::dashed(Rgba(1, 2, 3, 128), 1.0),
        );
        s.text(
            (1.0, 2.0),
            "a<b & \"c\"",
            TextSize::Small,
            Anchor::Middle,
            BACKGROUND,
        );
        s.clip(Some([0.0, 0.0, 5.0, 5.0]));
        s.circle((1.0, 1.0), 0.5, BACKGROUND);
        s.clip(None);
        let t = s.finish();
        assert!(t.contains("points=\"0,1.3 3,4\""), "{t}");
        assert!(
            t.contains("stroke-opacity=\"0.502\" stroke-width=\"1\""),
            "{t}"
        );
        assert!(t.contains("a&lt;b &amp; &quot;c&quot;"), "{t}");
        assert!(t.contains("clip-path=\"url(#clip1)\""));
        assert!(roxmltree::Document::parse(&t).is_ok());
    }

    #[test]
    fn raster_draws_opaque_colours_and_clips() {
        let mut r = Raster::new(10, 10, false).unwrap();
        r.clip(Some([0.0, 0.0, 5.0, 10.0]));
        r.rect(0.0, 0.0, 10.0, 10.0, Rgba::rgb(10, 20, 30), None);
        r.clip(None);
        let px = r.rgba();
        assert_eq!(&px[4 * 12..4 * 12 + 4], &[10, 20, 30, 255]);
        assert_eq!(&px[4 * 17..4 * 17 + 4], &[255, 255, 255, 255]);
        assert!(Raster::new(0, 10, true).is_err());
    }
}
