//! Where a field path sits in RON text.

/// 1-based line and column of the field at `path` (dot-separated names, `name[i]` for
/// list items) in RON `text`: each name is searched as `name:` after the previous one, and
/// list indices skip to the i-th top-level item. Falls back to the deepest name found.
pub fn locate(text: &str, path: &str) -> (usize, usize) {
    let mut offset = 0;
    for segment in path.split('.') {
        let (name, index) = match segment.split_once('[') {
            Some((name, rest)) => (name, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (segment, None),
        };
        match find_key(text, offset, name) {
            Some(at) => offset = at,
            None => break,
        }
        if let Some(i) = index
            && let Some(at) = nth_list_item(text, offset, i)
        {
            offset = at;
        }
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Byte offset of `name` followed by optional spaces and `:`, at or after `from`, outside comments.
fn find_key(text: &str, from: usize, name: &str) -> Option<usize> {
    let mut start = from;
    while let Some(rel) = text[start..].find(name) {
        let at = start + rel;
        let before_ok = text[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        let after = text[at + name.len()..].trim_start();
        let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let in_comment = text[line_start..at].contains("//");
        if before_ok && after.starts_with(':') && !in_comment {
            return Some(at);
        }
        start = at + name.len();
    }
    None
}

/// Byte offset of the start of the `index`-th item of the first `[...]` list after `from`.
fn nth_list_item(text: &str, from: usize, index: usize) -> Option<usize> {
    let open = from + text[from..].find('[')?;
    let (mut depth, mut item, mut item_start) = (0i32, 0usize, None);
    for (rel, c) in text[open + 1..].char_indices() {
        let at = open + 1 + rel;
        match c {
            '(' | '[' | '{' => {
                if depth == 0 && item_start.is_none() {
                    item_start = Some(at);
                }
                depth += 1;
            }
            ')' | '}' => depth -= 1,
            ']' if depth == 0 => return if item == index { item_start } else { None },
            ']' => depth -= 1,
            ',' if depth == 0 => {
                if item == index {
                    return item_start;
                }
                item += 1;
                item_start = None;
            }
            c if depth == 0 && !c.is_whitespace() && item_start.is_none() => item_start = Some(at),
            _ => {}
        }
        if item == index && item_start.is_some() && depth > 0 {
            return item_start;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_nested_fields_and_list_items() {
        let text = "Scenario(\n  name: \"x\",\n  world: World(\n    waves: Irregular(\n      hs_m: 50.0,\n    ),\n  ),\n  objects: [\n    Object(name: \"a\"),\n    Object(name: \"b\", mass_kg: -1),\n  ],\n)";
        assert_eq!(locate(text, "world.waves.hs_m"), (5, 7));
        assert_eq!(locate(text, "objects[1].mass_kg"), (10, 23));
        assert_eq!(locate(text, "objects[0]"), (9, 5));
    }

    #[test]
    fn a_missing_field_falls_back_to_the_deepest_name_found() {
        let text = "Scenario(\n  world: World(\n    seabed: Flat(),\n  ),\n)";
        assert_eq!(locate(text, "world.waves"), (2, 3));
        assert_eq!(locate(text, "nothing"), (1, 1));
        // A name in a comment is not the field.
        assert_eq!(locate("X(\n  // hs_m: 1\n  hs_m: 2,\n)", "hs_m"), (3, 3));
    }

    #[test]
    fn list_indices_skip_to_their_item_past_nested_brackets() {
        let text = "X(\n  apads: [\n    (id: 1, at: [(0, 1), (2, 3)], kp: 1),\n    (id: 2, at: [], kp: 2),\n    {id: 3, at: {\"a\": (1)}, kp: 3},\n  ],\n  list: [4, 5.5, -6],\n  my_hs_m: 1,\n  hs_m : 2,\n)";
        assert_eq!(locate(text, "apads[0]"), (3, 5));
        assert_eq!(locate(text, "apads[1].kp"), (4, 21));
        assert_eq!(locate(text, "apads[2]"), (5, 5));
        assert_eq!(locate(text, "apads[2].kp"), (5, 29));
        assert_eq!(locate(text, "list[0]"), (7, 10));
        assert_eq!(locate(text, "list[1]"), (7, 13));
        assert_eq!(locate(text, "list[2]"), (7, 18));
        // Beyond the list: its key.
        assert_eq!(locate(text, "apads[3]"), (2, 3));
        assert_eq!(locate(text, "list[3]"), (7, 3));
        // A longer name ending in the key is not the key; spaces may precede the colon.
        assert_eq!(locate(text, "hs_m"), (9, 3));
        // A key at the start of a line right after a leading newline.
        assert_eq!(locate("\nhs_m: 1", "hs_m"), (2, 1));
    }
}
