//! An error and its causes as the one line the CLI prints and Python raises.

/// `error` and its causes as one line, `outer: cause: …`, each cause given once: a cause
/// whose text the line already holds (as `thiserror`'s `{0}` and `{source}` put it there)
/// is not repeated.
pub fn one_line(error: &(dyn std::error::Error + 'static)) -> String {
    let mut line = String::new();
    let mut next = Some(error);
    while let Some(cause) = next {
        let text = cause.to_string();
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
        next = cause.source();
    }
    line
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[derive(Debug, thiserror::Error)]
    #[error("Foxglove log: {0}")]
    struct Wrapper(#[source] std::io::Error);

    #[derive(Debug, thiserror::Error)]
    #[error("writing out/dock.mcap")]
    struct Context(#[source] Wrapper);

    #[derive(Debug, thiserror::Error)]
    #[error("reading x.ron")]
    struct Reading(#[source] std::io::Error);

    #[test]
    fn each_cause_is_said_once() {
        let io = || std::io::Error::from(std::io::ErrorKind::StorageFull);
        // A cause repeated inside its wrapper's text is said once.
        assert_eq!(
            one_line(&Context(Wrapper(io()))),
            format!("writing out/dock.mcap: Foxglove log: {}", io())
        );
        // Causes the outer text does not hold are all kept, in order.
        assert_eq!(one_line(&Reading(io())), format!("reading x.ron: {}", io()));
    }
}
