//! 2-D marks drawn over a rendered [`Image`] (no depth test): lines and arrows for the
//! teaching view's force vectors. Coordinates are image pixels (x right, y down, pixel
//! (px, py) covers `[px, px + 1) × [py, py + 1)`), as [`super::Renderer::project`] returns them.
use super::Image;

/// Paints every pixel whose centre lies within `width / 2` of the segment `a`–`b`.
pub fn line(img: &mut Image, a: (f64, f64), b: (f64, f64), rgb: [u8; 3], width: f64) {
    let r = width / 2.0;
    let (x0, x1) = (a.0.min(b.0) - r, a.0.max(b.0) + r);
    let (y0, y1) = (a.1.min(b.1) - r, a.1.max(b.1) + r);
    let clip = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    for py in clip(y0, img.height)..clip(y1 + 1.0, img.height) {
        for px in clip(x0, img.width)..clip(x1 + 1.0, img.width) {
            let (cx, cy) = (px as f64 + 0.5 - a.0, py as f64 + 0.5 - a.1);
            let s = if len2 > 0.0 {
                ((cx * dx + cy * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (ex, ey) = (cx - s * dx, cy - s * dy);
            if ex * ex + ey * ey <= r * r {
                let i = 3 * (py * img.width + px);
                img.rgb[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }
}

/// An arrow from `a` to `b` with a head of `head` pixels (nothing when shorter than a pixel).
pub fn arrow(img: &mut Image, a: (f64, f64), b: (f64, f64), rgb: [u8; 3], width: f64, head: f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt();
    if len < 1.0 {
        return;
    }
    line(img, a, b, rgb, width);
    let (ux, uy) = (dx / len, dy / len);
    let h = head.min(len * 0.6);
    for s in [1.0, -1.0] {
        // ±30° from the shaft, pointing back.
        let (c, si) = (0.866, 0.5 * s);
        let (bx, by) = (-(ux * c - uy * si), -(ux * si + uy * c));
        line(img, b, (b.0 + h * bx, b.1 + h * by), rgb, width);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_paints_its_pixels_and_no_others() {
        let mut img = Image::new(10, 10, [0; 3]);
        line(&mut img, (2.0, 5.5), (9.0, 5.5), [255; 3], 1.0);
        assert_eq!(img.pixel(2, 5), [255; 3]);
        assert_eq!(img.pixel(8, 5), [255; 3]);
        assert_eq!(img.pixel(5, 3), [0; 3]);
        assert_eq!(img.pixel(0, 5), [0; 3]);
        // Off-image endpoints are clipped, not a panic.
        line(&mut img, (-20.0, -3.0), (30.0, 40.0), [9; 3], 3.0);
    }

    #[test]
    fn an_arrow_has_a_head_at_its_tip() {
        let mut img = Image::new(40, 40, [0; 3]);
        arrow(&mut img, (5.5, 20.5), (30.5, 20.5), [200, 0, 0], 1.0, 6.0);
        // The head's barbs reach above and below the shaft near the tip only.
        assert_eq!(img.pixel(26, 18), [200, 0, 0]);
        assert_eq!(img.pixel(10, 18), [0; 3]);
        // A zero-length arrow draws nothing.
        let mut blank = Image::new(8, 8, [0; 3]);
        arrow(&mut blank, (4.0, 4.0), (4.2, 4.0), [1; 3], 2.0, 3.0);
        assert_eq!(blank, Image::new(8, 8, [0; 3]));
    }
}
