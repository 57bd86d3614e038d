//! Hand-written runtime code cut into pieces, so generated code carries only what its model
//! uses. A source is a sequence of pieces, each starting with a marker line
//! `//@ NAME: NEEDED NEEDED ...` (the colon and the list are optional) and running to the
//! next marker.

pub struct Piece {
    pub name: &'static str,
    pub needs: Vec<&'static str>,
    pub code: &'static str,
}

pub fn parse(sources: &[&'static str]) -> Vec<Piece> {
    let mut pieces = Vec::new();
    for source in sources {
        let mut rest = *source;
        while let Some(start) = rest.find("//@ ") {
            let after = &rest[start + 4..];
            let line_end = after.find('\n').map_or(after.len(), |i| i + 1);
            let (header, body) = after.split_at(line_end);
            let (name, needs) = header.trim().split_once(':').unwrap_or((header.trim(), ""));
            let end = body.find("//@ ").unwrap_or(body.len());
            pieces.push(Piece { name: name.trim(), needs: needs.split_whitespace().collect(), code: &body[..end] });
            rest = &body[end..];
        }
    }
    pieces
}

/// The pieces `names` and everything they need, in source order.
pub fn closure<'p>(pieces: &'p [Piece], names: &[&str]) -> Vec<&'p Piece> {
    let mut wanted: Vec<&str> = names.to_vec();
    let mut i = 0;
    while i < wanted.len() {
        let piece = find(pieces, wanted[i]);
        for need in &piece.needs {
            if !wanted.contains(need) {
                wanted.push(need);
            }
        }
        i += 1;
    }
    pieces.iter().filter(|p| wanted.contains(&p.name)).collect()
}

pub fn find<'p>(pieces: &'p [Piece], name: &str) -> &'p Piece {
    pieces.iter().find(|p| p.name == name).unwrap_or_else(|| panic!("no runtime piece `{name}`"))
}

/// `code` without comment lines and indentation (the sources keep comments on lines of
/// their own, so this never cuts a statement).
pub fn compact(code: &str) -> String {
    let mut out = String::new();
    for line in code.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with("//")) {
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Checks a set of sources: unique names, needs that exist, no empty piece.
#[cfg(test)]
pub fn check(pieces: &[Piece]) {
    for (i, p) in pieces.iter().enumerate() {
        assert!(pieces[..i].iter().all(|q| q.name != p.name), "`{}` twice", p.name);
        for need in &p.needs {
            assert!(pieces.iter().any(|q| q.name == *need), "`{}` needs the missing `{need}`", p.name);
        }
        assert!(!p.code.trim().is_empty(), "`{}` is empty", p.name);
    }
}
