//! Figures written whole: a drawing is rendered in memory (SVG text or an RGB bitmap encoded
//! as PNG) and written through [`PartialFile`], so a failed or killed plot never leaves half a
//! picture under its name nor destroys the file it would have replaced.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingAreaErrorKind, DrawingBackend, IntoDrawingArea, SVGBackend};

use plunge_format::output::PartialFile;

/// The file format of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FigureFormat {
    /// Portable Network Graphics (plotters' bitmap backend, RGB, encoded by `image`).
    Png,
    /// Scalable Vector Graphics (plotters' SVG backend).
    Svg,
}

impl FigureFormat {
    /// The format named by `path`'s extension (`.png` or `.svg`, any case), if any.
    pub fn of_path(path: &Path) -> Option<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => Some(Self::Png),
            Some("svg") => Some(Self::Svg),
            _ => None,
        }
    }

    /// The file-name extension of this format.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Svg => "svg",
        }
    }
}

/// Result of drawing on a backend `DB`.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that can draw itself on any plotters backend.
pub trait Figure {
    /// Draws the whole figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Renders `figure` at `size_px` (width, height) in `format` and writes it to `path` whole.
/// The error is a sentence without the path (callers name the file).
pub fn write_figure(path: &Path, format: FigureFormat, size_px: (u32, u32), figure: &impl Figure) -> Result<(), String> {
    let bytes = match format {
        FigureFormat::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size_px).into_drawing_area();
                figure.draw(&root).map_err(|e| e.to_string())?;
                root.present().map_err(|e| e.to_string())?;
            }
            svg.into_bytes()
        }
        FigureFormat::Png => {
            let (width, height) = size_px;
            let mut rgb = vec![0u8; width as usize * height as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size_px).into_drawing_area();
                figure.draw(&root).map_err(|e| e.to_string())?;
                root.present().map_err(|e| e.to_string())?;
            }
            let mut png = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut png),
                &rgb,
                width,
                height,
                image::ColorType::Rgb8,
            )
            .map_err(|e| e.to_string())?;
            png
        }
    };
    PartialFile::write(path, &bytes).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::style::{RGBColor, WHITE};

    struct Square;
    impl Figure for Square {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            root.fill(&WHITE)?;
            root.draw_pixel((3, 4), &RGBColor(200, 10, 20))
        }
    }

    #[test]
    fn both_formats_are_written_whole_and_decodable() {
        let dir = std::env::temp_dir().join(format!("plunge-figure-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary folder");
        let png = dir.join("a.png");
        write_figure(&png, FigureFormat::Png, (8, 6), &Square).expect("png written");
        let decoded = image::open(&png).expect("png decoded").to_rgb8();
        assert_eq!(decoded.dimensions(), (8, 6));
        assert_eq!(decoded.get_pixel(3, 4).0, [200, 10, 20]);
        assert_eq!(decoded.get_pixel(0, 0).0, [255, 255, 255]);
        let svg = dir.join("a.svg");
        write_figure(&svg, FigureFormat::Svg, (8, 6), &Square).expect("svg written");
        let text = std::fs::read_to_string(&svg).expect("svg read");
        assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"), "{text}");
        assert!(PartialFile::leftovers(&png).is_empty() && PartialFile::leftovers(&svg).is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn extension_names_the_format() {
        assert_eq!(FigureFormat::of_path(Path::new("x/fig.PNG")), Some(FigureFormat::Png));
        assert_eq!(FigureFormat::of_path(Path::new("fig.svg")), Some(FigureFormat::Svg));
        assert_eq!(FigureFormat::of_path(Path::new("fig.pdf")), None);
    }
}
