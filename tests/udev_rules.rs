//! The udev rules shipped in `contrib/udev/`: every rule parses as udev reads it (comma-separated
//! `KEY op "value"` pairs with a known operator), and the rules do what the README's bench
//! chapter says they do: the U2D2's latency timer at 1 ms and its `/dev/armlab-arm` link, and
//! the Kinect's devices open to the plugdev group. (This machine has no `udevadm` to verify
//! them with; the parse follows udev(7).)

#![allow(clippy::unwrap_used)]

/// One `KEY op "value"` of a rule.
#[derive(Debug, Clone, PartialEq)]
struct Pair {
    key: String,
    op: String,
    value: String,
}

/// A rule's pairs, or what is wrong with it.
fn parse_rule(line: &str) -> Result<Vec<Pair>, String> {
    let mut pairs = Vec::new();
    let mut rest = line.trim();
    while !rest.is_empty() {
        let op_at = rest
            .find(['=', '!', '+', '-', ':'])
            .ok_or_else(|| format!("no operator in {rest:?}"))?;
        let key = rest[..op_at].trim();
        let valid_key = key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_{}/.".contains(c));
        if key.is_empty() || !valid_key {
            return Err(format!("bad key {key:?}"));
        }
        let after = &rest[op_at..];
        let op = ["==", "!=", "+=", "-=", ":=", "="]
            .into_iter()
            .find(|op| after.starts_with(op))
            .ok_or_else(|| format!("bad operator after {key}"))?;
        let after = after[op.len()..].trim_start();
        let Some(quoted) = after.strip_prefix('"') else {
            return Err(format!("{key}: the value is not quoted"));
        };
        let end = quoted
            .find('"')
            .ok_or_else(|| format!("{key}: unterminated value"))?;
        pairs.push(Pair {
            key: key.to_string(),
            op: op.to_string(),
            value: quoted[..end].to_string(),
        });
        rest = quoted[end + 1..].trim_start();
        if let Some(r) = rest.strip_prefix(',') {
            rest = r.trim_start();
        } else if !rest.is_empty() {
            return Err(format!("no comma after {key}"));
        }
    }
    Ok(pairs)
}

fn rules() -> Vec<Vec<Pair>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/contrib/udev/99-armlab.rules");
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| parse_rule(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn has(rule: &[Pair], key: &str, op: &str, value: &str) -> bool {
    rule.iter()
        .any(|p| p.key == key && p.op == op && p.value == value)
}

#[test]
fn the_parser_refuses_what_udev_would_refuse() {
    assert!(parse_rule(r#"SUBSYSTEM=="tty", MODE="0660""#).is_ok());
    assert!(parse_rule(r#"SUBSYSTEM=="tty" MODE="0660""#).is_err());
    assert!(parse_rule(r#"SUBSYSTEM==tty"#).is_err());
    assert!(parse_rule(r#"SUBSYSTEM=="tty"#).is_err());
    assert!(parse_rule(r#"SUB SYSTEM=="tty""#).is_err());
}

#[test]
fn the_u2d2_gets_a_1_ms_latency_timer_and_a_stable_link_and_the_kinect_opens_to_plugdev() {
    let rules = rules();
    let u2d2 = rules
        .iter()
        .find(|r| {
            has(r, "ATTRS{idVendor}", "==", "0403") && has(r, "ATTRS{idProduct}", "==", "6014")
        })
        .expect("a rule for the U2D2");
    assert!(has(u2d2, "ATTR{device/latency_timer}", "=", "1"));
    assert!(has(u2d2, "SYMLINK", "+=", "armlab-arm"));
    assert!(has(u2d2, "GROUP", "=", "dialout"));
    assert!(
        rules
            .iter()
            .any(|r| has(r, "DRIVER", "==", "ftdi_sio") && has(r, "ATTR{latency_timer}", "=", "1")),
        "other FTDI adapters"
    );
    for product in ["02b0", "02ad", "02ae", "02c2", "02be", "02bf"] {
        assert!(
            rules.iter().any(|r| has(r, "ATTRS{idVendor}", "==", "045e")
                && has(r, "ATTRS{idProduct}", "==", product)
                && has(r, "GROUP", "=", "plugdev")),
            "Kinect device {product}"
        );
    }
}
