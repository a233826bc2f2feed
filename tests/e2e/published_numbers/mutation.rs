//! The mutation test of issue 25: every checked prose number, changed by
//! one in its last digit (in memory), must make its doc's check fail.

use super::bindings::Ctx;
use super::check::check_text;
use super::docs::{lines, prose_docs, read};

/// Each checked prose number (bound or an input) with its last digit one up
/// and one down (where that is still a digit) is checked again; a mutant the
/// check accepts is a survivor. Prints the counts the closing note
/// quotes; asserts there are mutants and no survivors.
#[test]
fn every_prose_number_is_pinned_by_its_check() {
    let ctx = Ctx::new();
    let mut survivors = Vec::new();
    let (mut mutants, mut bound, mut inputs) = (0, 0, 0);
    for doc in prose_docs(&ctx.entries) {
        let text = read(&doc);
        let Ok(checked) = check_text(&ctx, &doc, &text, None) else {
            continue; // every_published_number_is_generated_or_bound reports it
        };
        bound += checked.bound;
        inputs += checked.inputs;
        for n in &checked.numbers {
            let last = text[n.start..n.end]
                .rfind(|c: char| c.is_ascii_digit())
                .map(|i| n.start + i)
                .expect("a number has a digit");
            let d = text.as_bytes()[last] - b'0';
            for changed in [d.checked_add(1).filter(|&d| d <= 9), d.checked_sub(1)]
                .into_iter()
                .flatten()
            {
                mutants += 1;
                let mut mutated = text.clone().into_bytes();
                mutated[last] = b'0' + changed;
                let mutated = String::from_utf8(mutated).expect("a digit for a digit");
                if check_text(&ctx, &doc, &mutated, None).is_ok() {
                    let line = lines(&text[..last]) + 1;
                    survivors.push(format!(
                        "{doc}:{line}: {} → {}",
                        &text[n.start..n.end],
                        &mutated[n.start..n.end]
                    ));
                }
            }
        }
    }
    eprintln!(
        "published numbers, mutation test: {} numbers checked ({bound} bound to a source value, {inputs} inputs), {mutants} mutants, {} survivors",
        bound + inputs,
        survivors.len()
    );
    assert!(mutants > 0, "no prose number was checked");
    assert!(
        survivors.is_empty(),
        "{} of {mutants} one-digit changes pass the check:\n  {}",
        survivors.len(),
        survivors.join("\n  ")
    );
}
