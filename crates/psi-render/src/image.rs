//! 8-bit PNG output of the linear color (no gamma, as VTK writes).

use crate::integrate::Image;
use crate::Error;
use std::path::Path;

/// Quantize linear [0, 1] to 8 bits (clamped, rounded).
pub fn to_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Write `image` as an 8-bit RGB PNG, atomically (temporary file + rename).
pub fn write_png(path: &Path, image: &Image) -> Result<(), Error> {
    let mut data = Vec::with_capacity(image.pixels.len() * 3);
    for p in &image.pixels {
        data.extend(p.iter().map(|&c| to_u8(c)));
    }
    let (w, h) = (
        u32::try_from(image.width).map_err(|_| Error::Usage("image too wide".into()))?,
        u32::try_from(image.height).map_err(|_| Error::Usage("image too tall".into()))?,
    );
    psi_lookup::format::write_atomically(path, |out| {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&data)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
    .map_err(|e| Error::io(path, e))
}

/// Read an 8-bit RGB or RGBA PNG back as linear [0, 1] color.
pub fn read_png(path: &Path) -> Result<Image, Error> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: String| Error::Png {
        path: path.to_path_buf(),
        message: m,
    };
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(|e| bad(e.to_string()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| bad("image too large".into()))?;
    if size > 1 << 30 {
        return Err(bad("image too large".into()));
    }
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| bad(e.to_string()))?;
    let ch = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Indexed => return Err(bad("indexed PNG".into())),
    };
    let pixels = buf[..info.buffer_size()]
        .chunks_exact(ch)
        .map(|p| {
            if ch < 3 {
                [f32::from(p[0]) / 255.0; 3]
            } else {
                [0, 1, 2].map(|c| f32::from(p[c]) / 255.0)
            }
        })
        .collect();
    Ok(Image {
        width: info.width as usize,
        height: info.height as usize,
        pixels,
    })
}
