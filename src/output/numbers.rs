//! Number formats shared by the text tables: a compact default and a fixed-point one that
//! turns scientific where a diverged run's figures would break the columns.

pub(crate) fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// From this magnitude on, [`fmt_fixed`] writes a number in scientific notation.
pub(crate) const SCIENTIFIC_FROM: f64 = 1e6;

/// `v` with `decimals` decimals, right-aligned in `width` columns (0: no padding); from
/// |v| ≥ [`SCIENTIFIC_FROM`] on (a diverged run's figures) in scientific notation instead, with
/// as many mantissa digits (3 at most) as fit in `width`, so that the column stays readable
/// and, where the notation fits, as wide as before. Below that, exactly `{v:>width$.decimals$}`.
pub(crate) fn fmt_fixed(v: f64, decimals: usize, width: usize) -> String {
    if !v.is_finite() || v.abs() < SCIENTIFIC_FROM {
        return format!("{v:>width$.decimals$}");
    }
    let mut text = format!("{v:.3e}");
    for digits in (0..3).rev() {
        if width == 0 || text.chars().count() <= width {
            break;
        }
        text = format!("{v:.digits$e}");
    }
    format!("{text:>width$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_below_a_million_scientific_above_within_the_width() {
        // Below 1e6: exactly the fixed-point format, padded.
        assert_eq!(fmt_fixed(12.345678, 2, 7), format!("{:>7.2}", 12.345678));
        assert_eq!(
            fmt_fixed(999_999.994, 2, 17),
            format!("{:>17.2}", 999_999.994)
        );
        assert_eq!(fmt_fixed(-0.5, 4, 8), format!("{:>8.4}", -0.5));
        assert_eq!(fmt_fixed(0.1234, 3, 0), "0.123");
        assert_eq!(fmt_fixed(f64::NAN, 2, 6), format!("{:>6.2}", f64::NAN));
        assert_eq!(fmt_fixed(f64::INFINITY, 2, 6), "   inf");
        // From 1e6 on: scientific, in the column's width.
        assert_eq!(fmt_fixed(1e6, 2, 17), format!("{:>17}", "1.000e6"));
        let huge = 1.5405714940005195e88;
        assert_eq!(fmt_fixed(huge, 2, 17), format!("{:>17}", "1.541e88"));
        assert_eq!(fmt_fixed(huge, 2, 7), "1.54e88");
        assert_eq!(fmt_fixed(-huge, 4, 8), "-1.54e88");
        assert_eq!(fmt_fixed(-huge, 4, 7), "-1.5e88");
        assert_eq!(fmt_fixed(-huge, 4, 5), "-2e88");
        assert_eq!(fmt_fixed(huge, 3, 0), "1.541e88");
        for w in [7, 8, 10, 17, 19] {
            assert_eq!(fmt_fixed(5.196e85, 2, w).chars().count(), w);
        }
    }
}
