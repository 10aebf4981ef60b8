//! Camera frames as PNG files.
use std::path::Path;
use vtlift_sim::env::IMAGE_SIZE;

/// Encodes one 64 × 64 RGB image (row 0 on top) as PNG bytes.
pub fn png_bytes(rgb: &[u8]) -> Result<Vec<u8>, String> {
    png_rgb(rgb, IMAGE_SIZE, IMAGE_SIZE)
}

/// Encodes a `width × height` RGB image (row 0 on top) as PNG bytes.
pub fn png_rgb(rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>, String> {
    if rgb.len() != width * height * 3 {
        return Err(format!(
            "an image of {} bytes is not {width} × {height} RGB",
            rgb.len()
        ));
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(rgb).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Writes `frame_000.png` … for every observation that has an image.
pub fn write_frames(
    dir: &Path,
    observations: &[vtlift_sim::env::Observation],
) -> Result<usize, String> {
    let mut n = 0;
    for o in observations {
        if let Some(rgb) = &o.rgb {
            let bytes = png_bytes(rgb)?;
            crate::report::write_atomic(dir.join(format!("frame_{:03}.png", o.i)), &bytes)
                .map_err(|e| e.to_string())?;
            n += 1;
        }
    }
    Ok(n)
}
