//! Fragment colours. Class ids are u16 in Rerun while fragment ids (the smallest node index of
//! the fragment) go up to N - 1, so the class id is derived from the fragment id: 0 for the
//! largest fragment (by mass, neutral grey), otherwise `1 + (hash(id) % 1023)`, coloured by a
//! static 1024-entry palette.

/// Number of palette colours for the fragments that are not the largest one.
pub const PALETTE: u64 = 1023;

/// Class id of a node in fragment `fragment`, given the id of the largest fragment.
pub fn class_of(fragment: u32, largest: u32) -> u16 {
    if fragment == largest {
        0
    } else {
        let h = (fragment as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32;
        (1 + h % PALETTE) as u16
    }
}

/// The colour of class id `k` (0 = the largest fragment) as RGB: hues by the golden angle,
/// two alternating saturation/value levels.
pub fn class_colour(k: u16) -> [u8; 3] {
    if k == 0 {
        return [175, 175, 180];
    }
    let h = (k as f64 * 0.618_033_988_749_895).fract();
    let (s, val) = if k.is_multiple_of(2) {
        (0.75, 0.95)
    } else {
        (0.55, 0.80)
    };
    hsv(h, s, val)
}

fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    let (r, g, b) = match i as i64 % 6 {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_ids_are_stable_and_the_largest_is_zero() {
        assert_eq!(class_of(7, 7), 0);
        for f in 0..10_000u32 {
            let c = class_of(f, u32::MAX);
            assert!((1..=PALETTE as u16).contains(&c));
            assert_eq!(c, class_of(f, u32::MAX));
        }
        assert_eq!(class_colour(0), [175, 175, 180]);
        assert_ne!(class_colour(1), class_colour(2));
    }
}
