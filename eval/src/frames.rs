//! Camera frames as PNG files.
use std::path::Path;
use vtlift_sim::env::IMAGE_SIZE;

use crate::Error;

/// Encodes one 64 × 64 RGB image (row 0 on top) as PNG bytes.
pub fn png_bytes(rgb: &[u8]) -> Result<Vec<u8>, Error> {
    png_rgb(rgb, IMAGE_SIZE, IMAGE_SIZE)
}

/// Encodes a `width × height` RGB image (row 0 on top) as PNG bytes.
pub fn png_rgb(rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>, Error> {
    if rgb.len() != width * height * 3 {
        return Err(Error::Image(format!(
            "{} bytes are not {width} × {height} RGB",
            rgb.len()
        )));
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let png = |e: png::EncodingError| Error::Image(e.to_string());
        let mut w = enc.write_header().map_err(png)?;
        w.write_image_data(rgb).map_err(png)?;
    }
    Ok(out)
}

/// Writes `frame_000.png` … for every observation that has an image.
pub fn write_frames(
    dir: &Path,
    observations: &[vtlift_sim::env::Observation],
) -> Result<usize, Error> {
    let mut n = 0;
    for o in observations {
        if let Some(rgb) = &o.rgb {
            let bytes = png_bytes(rgb)?;
            crate::report::write_atomic(dir.join(format!("frame_{:03}.png", o.i)), &bytes)?;
            n += 1;
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_of_the_wrong_size_is_an_image_error() {
        let e = png_rgb(&[0; 10], 2, 2).unwrap_err();
        assert!(matches!(e, Error::Image(_)), "{e:?}");
        assert!(e.to_string().contains("10 bytes are not 2 × 2 RGB"), "{e}");
        let png = png_rgb(&[0; 12], 2, 2).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
