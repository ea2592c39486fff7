//! The few pieces of SVG text the charts need: escaping and short, stable number formatting.

/// `s` with the five XML special characters escaped, safe in text and attribute values.
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Characters XML 1.0 forbids (controls other than tab, newline, return).
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Largest pixel coordinate written; anything beyond is clamped (the clip path hides it).
const MAX_PX: f64 = 1e5;

/// A pixel coordinate with one decimal, trailing `.0` dropped: `12.3`, `40`, `-7.5`.
pub(crate) fn px(v: f64) -> String {
    let v = if v.is_finite() {
        v.clamp(-MAX_PX, MAX_PX)
    } else {
        0.0
    };
    let s = format!("{v:.1}");
    let s = s.strip_suffix(".0").unwrap_or(&s);
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Estimated width of `s` set in a sans-serif face at `font_px`, px, from DejaVu Sans's
/// advance widths rounded up by character class (capitals ≈ 0.72 em, digits 0.64, lower case
/// 0.6, space and narrow punctuation 0.34), so labels laid out with it do not touch in
/// DejaVu Sans, Helvetica or Arial.
pub(crate) fn text_width_px(s: &str, font_px: f64) -> f64 {
    s.chars()
        .map(|c| match c {
            'A'..='Z' | 'm' | 'w' | '%' | '@' => 0.78,
            '0'..='9' => 0.64,
            'i' | 'j' | 'l' | ' ' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' => 0.34,
            '(' | ')' | '[' | ']' | 'f' | 't' | 'r' | '/' | '-' => 0.45,
            _ => 0.62,
        })
        .sum::<f64>()
        * font_px
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_controls() {
        assert_eq!(
            esc("a<b & \"c\" 'd'>\u{1}"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt; "
        );
    }

    #[test]
    fn pixel_numbers_are_short_and_finite() {
        assert_eq!(px(12.34), "12.3");
        assert_eq!(px(40.0), "40");
        assert_eq!(px(-0.01), "0");
        assert_eq!(px(f64::NAN), "0");
        assert_eq!(px(1e300), "100000");
    }
}
