//! Generated blocks in hand-written markdown (docs/RESULTS.md): a run rewrites only what lies
//! between its markers, so the prose around a block survives every regeneration.
//!
//! ```text
//! <!-- BEGIN GENERATED er: refshare experiment ER ... -->
//! ...
//! <!-- END GENERATED er -->
//! ```

/// The opening marker of block `name` (the command that regenerates it follows on the line).
fn begin(name: &str) -> String {
    format!("<!-- BEGIN GENERATED {name}")
}

fn end(name: &str) -> String {
    format!("<!-- END GENERATED {name} -->")
}

/// `text` with block `name` replaced by `body` (appended at the end when absent). `command` is
/// written into the opening marker.
pub fn replace_block(text: &str, name: &str, command: &str, body: &str) -> String {
    let block = format!("{}: {command} -->\n{}\n{}\n", begin(name), body.trim_end(), end(name));
    let (open, close) = (begin(name), end(name));
    match (text.find(&open), text.find(&close)) {
        (Some(a), Some(b)) if b > a => {
            let after = &text[b + close.len()..];
            format!("{}{block}{}", &text[..a], after.strip_prefix('\n').unwrap_or(after))
        }
        _ => {
            let mut out = text.trim_end().to_string();
            if !out.is_empty() {
                out.push_str("\n\n");
            }
            out.push_str(&block);
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_is_replaced_and_the_prose_around_it_kept() {
        let text = replace_block("# Results\n\nintro\n", "er", "cmd 1", "table 1");
        assert!(text.starts_with("# Results\n\nintro\n\n<!-- BEGIN GENERATED er: cmd 1 -->\ntable 1\n"));
        let edited = text.clone() + "\nhand-written reading\n";
        let again = replace_block(&edited, "er", "cmd 2", "table 2");
        assert!(again.contains("table 2") && !again.contains("table 1") && again.contains("cmd 2"));
        assert!(again.contains("intro") && again.ends_with("\nhand-written reading\n"), "{again}");
        let two = replace_block(&again, "paper", "cmd", "plots");
        assert!(two.contains("table 2") && two.contains("plots"));
    }
}
