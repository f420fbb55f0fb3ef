//! Marks drawn apart from the lines (diverged runs, unresolved errors) spread so that none
//! covers another.

/// `marks` (pixels) moved along y by `step` until each is at least `gap` pixels (on either
/// axis) from every mark placed before it; the first mark of a spot stays where it is.
pub(crate) fn spread(marks: &[(i32, i32)], gap: i32, step: i32) -> Vec<(i32, i32)> {
    let mut placed: Vec<(i32, i32)> = Vec::with_capacity(marks.len());
    for &(x, y) in marks {
        let mut y = y;
        while placed
            .iter()
            .any(|p| (p.0 - x).abs() < gap && (p.1 - y).abs() < gap)
        {
            y += step;
        }
        placed.push((x, y));
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::spread;

    #[test]
    fn no_two_spread_marks_are_closer_than_the_gap() {
        let marks = [(100, 10), (103, 10), (100, 10), (140, 10), (98, 22)];
        let out = spread(&marks, 11, 12);
        for (i, a) in out.iter().enumerate() {
            for b in &out[..i] {
                assert!(
                    (a.0 - b.0).abs() >= 11 || (a.1 - b.1).abs() >= 11,
                    "{a:?} covers {b:?} in {out:?}"
                );
            }
        }
        // Marks with room keep their place; x never changes.
        assert_eq!(out[0], (100, 10));
        assert_eq!(out[3], (140, 10));
        assert!(out.iter().zip(&marks).all(|(a, b)| a.0 == b.0));
    }
}
