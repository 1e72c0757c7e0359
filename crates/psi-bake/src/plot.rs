//! `psi-bake plot`: two heatmaps side by side in one PNG.
//!
//! Left: Ψ at the stored nodes, one pixel per node, 0 dark to 1 bright.
//! Right: log₁₀ of the bilinear lookup error at the centre of every cell,
//! from 1e-10 (dark) to 1e-4 (bright); exact zeros are drawn darkest.
//! Both share the table's layout: x = back axis (γ_b to the right), y =
//! front axis (γ_f downward, row 0 at the top, as in the files). A 4-pixel
//! gap separates them.

use std::path::Path;

use psi_lookup::PsiTable;

use crate::verify::cell_center_errors;

/// Lower end of the error scale.
pub const ERROR_MIN: f64 = 1e-10;
/// Upper end of the error scale.
pub const ERROR_MAX: f64 = 1e-4;
const GAP: usize = 4;

/// A perceptually ordered dark-to-bright colormap (viridis, by a degree-6
/// polynomial fit of Matplotlib's table), for t ∈ [0, 1].
fn viridis(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    const C: [[f64; 3]; 7] = [
        [0.277_727, 0.005_407, 0.334_099],
        [0.105_093, 1.404_613, 1.384_590],
        [-0.330_861, 0.214_847, 0.095_095],
        [-4.634_230, -5.799_100, -19.332_440],
        [6.228_270, 14.179_933, 56.690_552],
        [4.776_385, -13.745_145, -65.353_032],
        [-5.435_455, 4.645_852, 26.312_435],
    ];
    let mut rgb = [0u8; 3];
    for (c, out) in rgb.iter_mut().enumerate() {
        let mut v = 0.0;
        for k in (0..7).rev() {
            v = v * t + C[k][c];
        }
        *out = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    }
    rgb
}

/// Render the two heatmaps as RGB8 pixels; returns (width, height, pixels).
#[must_use]
pub fn render(table: &PsiTable) -> (usize, usize, Vec<u8>) {
    let (w, h) = (table.width(), table.height());
    let errors = cell_center_errors(table);
    let img_w = w + GAP + (w - 1);
    let mut px = vec![255u8; img_w * h * 3];
    for j in 0..h {
        for i in 0..w {
            let v = f64::from(table.values()[j * w + i]);
            let o = (j * img_w + i) * 3;
            px[o..o + 3].copy_from_slice(&viridis(v));
        }
        if j + 1 < h {
            for i in 0..w - 1 {
                let e = errors[j * (w - 1) + i];
                let t = if e > 0.0 {
                    (e.log10() - ERROR_MIN.log10()) / (ERROR_MAX.log10() - ERROR_MIN.log10())
                } else {
                    0.0
                };
                let o = (j * img_w + w + GAP + i) * 3;
                px[o..o + 3].copy_from_slice(&viridis(t));
            }
        }
    }
    (img_w, h, px)
}

/// Write the heatmaps to a PNG file, atomically.
pub fn write_png(table: &PsiTable, path: &Path) -> std::io::Result<()> {
    let (w, h, px) = render(table);
    psi_lookup::format::write_atomically(path, |file| {
        let mut enc = png::Encoder::new(file, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&px)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}
