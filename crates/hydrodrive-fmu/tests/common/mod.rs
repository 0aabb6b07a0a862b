//! Helpers shared by the FMU's tests.

/// `(value reference, name, min, max)` of each variable of the description `xml` that `keep`
/// picks (given its `ScalarVariable` element's text), the bounds of its `Real` parsed back from
/// the text.
pub fn declared_bounds(xml: &str, keep: impl Fn(&str) -> bool) -> Vec<(u32, String, f64, f64)> {
    let attr = |s: &str, name: &str| -> Option<String> {
        let start = s.find(&format!(" {name}=\""))? + name.len() + 3;
        let len = s[start..].find('"')?;
        Some(s[start..start + len].to_owned())
    };
    xml.split("<ScalarVariable")
        .skip(1)
        .filter(|v| keep(v))
        .map(|v| {
            let real = &v[v.find("<Real").expect("a Real")..];
            let number = |name| {
                attr(real, name)
                    .unwrap_or_else(|| panic!("{name} in {v}"))
                    .parse::<f64>()
                    .expect("a number")
            };
            (
                attr(v, "valueReference")
                    .and_then(|r| r.parse().ok())
                    .expect("a value reference"),
                attr(v, "name").expect("a name"),
                number("min"),
                number("max"),
            )
        })
        .collect()
}
