//! The parameter convention of wrmr models: a comment line
//! `-- @param a[INDEX] NAME MIN..MAX = DEFAULT  (description)` per parameter, from which tools
//! take slider ranges and default values (examples/README.md).

/// One documented parameter; `index` is 1-based as in HyperFun.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ParamSpec {
    pub index: usize,
    pub name: String,
    pub min: f64,
    pub max: f64,
    pub default: f64,
    pub description: String,
}

/// Every `@param` line of a source, in order; malformed ones are reported with their line.
pub fn parse(source: &str) -> (Vec<ParamSpec>, Vec<(usize, String)>) {
    let mut specs = Vec::new();
    let mut problems = Vec::new();
    for (number, line) in source.lines().enumerate() {
        let Some(rest) = line.trim_start().strip_prefix("--").map(str::trim_start) else { continue };
        let Some(rest) = rest.strip_prefix("@param") else { continue };
        match parse_spec(rest.trim()) {
            Ok(spec) => specs.push(spec),
            Err(message) => problems.push((number + 1, message)),
        }
    }
    (specs, problems)
}

fn parse_spec(text: &str) -> Result<ParamSpec, String> {
    let usage = "expected `@param a[INDEX] NAME MIN..MAX = DEFAULT`";
    let text = text.strip_prefix("a[").or_else(|| text.strip_prefix("A[")).ok_or(usage)?;
    let (index, text) = text.split_once(']').ok_or(usage)?;
    let index: usize = index.trim().parse().map_err(|_| format!("`{index}` is not an index"))?;
    let mut words = text.split_whitespace();
    let name = words.next().ok_or(usage)?.to_string();
    let range = words.next().ok_or(usage)?;
    let (min, max) = range.split_once("..").ok_or(usage)?;
    let number = |t: &str| t.trim().parse::<f64>().map_err(|_| format!("`{t}` is not a number"));
    let (min, max) = (number(min)?, number(max)?);
    if words.next() != Some("=") {
        return Err(usage.into());
    }
    let default = number(words.next().ok_or(usage)?)?;
    let description = words.collect::<Vec<_>>().join(" ");
    let description = description.trim_start_matches('(').trim_end_matches(')').to_string();
    if index == 0 || !(min <= default && default <= max) {
        return Err(format!("a[{index}]: the index must be at least 1 and the default within {min}..{max}"));
    }
    Ok(ParamSpec { index, name, min, max, default, description })
}

/// The parameter values tools use by default: each documented default, 0 elsewhere.
pub fn defaults(specs: &[ParamSpec], count: usize) -> Vec<f64> {
    let mut values = vec![0.0; count];
    for spec in specs {
        if let Some(v) = values.get_mut(spec.index - 1) {
            *v = spec.default;
        }
    }
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_and_defaults() {
        let src = "-- @param a[2] radius 0.5..3 = 1.5  (radius of the ball)\nm(x[3], a[2]) {\n  -- @param a[1] mode 0..1 = 1\n m = 1; }\n-- @param a[x] bad\n";
        let (specs, problems) = parse(src);
        assert_eq!(specs.len(), 2);
        assert_eq!(
            specs[0],
            ParamSpec {
                index: 2,
                name: "radius".into(),
                min: 0.5,
                max: 3.0,
                default: 1.5,
                description: "radius of the ball".into()
            }
        );
        assert_eq!(specs[1].default, 1.0);
        assert_eq!(problems, vec![(5, "`x` is not an index".to_string())]);
        assert_eq!(defaults(&specs, 3), vec![1.0, 1.5, 0.0]);
    }

    #[test]
    fn a_default_outside_its_range_is_a_problem() {
        let (specs, problems) = parse("-- @param a[1] r 0..1 = 2");
        assert!(specs.is_empty());
        assert!(problems[0].1.contains("within 0..1"));
    }
}
