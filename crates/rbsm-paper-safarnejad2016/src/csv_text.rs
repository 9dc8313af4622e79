//! A small reader for the CSV this project writes (`rbsm-io`: comma-separated, fields with a
//! comma, quote or newline in double quotes, quotes doubled, `\n` line ends). It reads the
//! transcribed paper tables, the files merged by `--only` and the files compared by `--check`.

use crate::PaperError;

/// Splits CSV text into records of fields (quotes removed). A trailing newline does not make an
/// empty record; `\r\n` line ends are accepted.
///
/// # Errors
/// [`PaperError::Csv`] (naming `file` and the line) for an unterminated quote or a character
/// after a closing quote.
pub fn parse_csv(file: &str, text: &str) -> Result<Vec<Vec<String>>, PaperError> {
    let mut records = Vec::new();
    let mut record = Vec::new();
    let mut field = String::new();
    let mut chars = text.chars().peekable();
    let mut line = 1usize;
    let mut quoted = false;
    let mut after_quote = false;
    let mut any = false;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => {
                    quoted = false;
                    after_quote = true;
                }
                '\n' => {
                    line += 1;
                    field.push(c);
                }
                _ => field.push(c),
            }
            continue;
        }
        match c {
            ',' => {
                record.push(std::mem::take(&mut field));
                after_quote = false;
                any = true;
            }
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
                after_quote = false;
                any = false;
                line += 1;
            }
            '"' if field.is_empty() && !after_quote => {
                quoted = true;
                any = true;
            }
            _ if after_quote => {
                return Err(PaperError::Csv {
                    file: file.to_owned(),
                    line,
                    why: format!("character `{c}` after a closing quote"),
                });
            }
            _ => {
                field.push(c);
                any = true;
            }
        }
    }
    if quoted {
        return Err(PaperError::Csv {
            file: file.to_owned(),
            line,
            why: "unterminated quoted field".into(),
        });
    }
    if any || !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rbsm_io::{CsvTable, Field};

    #[test]
    fn reads_back_what_rbsm_io_writes() {
        let mut t = CsvTable::new(&["a", "b,c", "d"]);
        t.push(
            "t",
            vec![Field::from("x \"y\", z"), Field::Float(1.5), Field::Empty],
        )
        .unwrap();
        t.push(
            "t",
            vec![Field::Int(3), Field::from("line\nbreak"), Field::from("")],
        )
        .unwrap();
        let rows = parse_csv("t", t.as_str()).unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[0], ["a", "b,c", "d"]);
        assert_eq!(rows[1], ["x \"y\", z", "1.500000000000e0", ""]);
        assert_eq!(rows[2], ["3", "line\nbreak", ""]);
    }

    #[test]
    fn malformed_text_names_the_line() {
        let e = parse_csv("f.csv", "a,b\n\"open,c\n").unwrap_err();
        assert!(e.to_string().contains("f.csv"), "{e}");
        let e = parse_csv("f.csv", "a,b\n\"x\"y,c\n").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
    }

    #[test]
    fn accepts_crlf_and_a_missing_final_newline() {
        let rows = parse_csv("t", "a,b\r\n1,2").unwrap();
        assert_eq!(rows, vec![vec!["a", "b"], vec!["1", "2"]]);
    }
}
