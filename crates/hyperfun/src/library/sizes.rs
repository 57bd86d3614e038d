//! Size rules for array arguments, shared by every group's `check_sizes`: each says which
//! argument is wrong, what it should hold and what it holds.

/// The size of argument `arg` (0-based) as `check_sizes` gets it.
pub(super) fn size_of(sizes: &[usize], arg: usize) -> usize {
    sizes.get(arg).copied().unwrap_or(0)
}

/// "1 item", "3 items".
pub(super) fn items(n: usize) -> String {
    format!("{n} item{}", if n == 1 { "" } else { "s" })
}

/// Requires argument `arg` (0-based), described as `what` ("the centre"), to have `n` items.
pub(super) fn exactly(sizes: &[usize], arg: usize, what: &str, n: usize) -> Result<(), String> {
    match size_of(sizes, arg) {
        found if found == n => Ok(()),
        found => Err(format!("{what} (argument {}) must have {}, not {found}", arg + 1, items(n))),
    }
}

/// Requires argument `arg` (0-based) to have at least `n` items.
pub(super) fn at_least(sizes: &[usize], arg: usize, what: &str, n: usize) -> Result<(), String> {
    match size_of(sizes, arg) {
        found if found >= n => Ok(()),
        found => Err(format!("{what} (argument {}) must have at least {}, not {found}", arg + 1, items(n))),
    }
}

/// Requires argument `arg` to have as many items as argument `like`, described as `like_what`.
pub(super) fn same_size(sizes: &[usize], arg: usize, what: &str, like: usize, like_what: &str) -> Result<(), String> {
    let (found, n) = (size_of(sizes, arg), size_of(sizes, like));
    if found == n {
        Ok(())
    } else {
        Err(format!("{what} (argument {}) must have {} like {like_what}, not {found}", arg + 1, items(n)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_argument_and_both_sizes() {
        assert_eq!(
            exactly(&[3, 2], 1, "the centre", 3),
            Err("the centre (argument 2) must have 3 items, not 2".into())
        );
        assert_eq!(exactly(&[3, 3], 1, "the centre", 3), Ok(()));
        assert_eq!(
            at_least(&[2], 0, "the point", 3),
            Err("the point (argument 1) must have at least 3 items, not 2".into())
        );
        assert_eq!(at_least(&[1], 0, "the output", 1), Ok(()));
        assert_eq!(
            same_size(&[3, 4, 5], 2, "z0", 1, "x0"),
            Err("z0 (argument 3) must have 4 items like x0, not 5".into())
        );
    }
}
