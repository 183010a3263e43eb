//! Numbers as they are read aloud: cardinals, ordinals, years and decimals.
//!
//! Written by hand: the Rust number-to-words crates either stop at cardinals or read "1984" as
//! "one thousand nine hundred eighty-four", which is not what a speaker says; the rules here are
//! the few that American read speech follows (and all their words are in CMUdict).

const ONES: [&str; 20] = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
];
const TENS: [&str; 10] = [
    "", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety",
];
const SCALES: [(u64, &str); 4] = [
    (1_000_000_000_000, "trillion"),
    (1_000_000_000, "billion"),
    (1_000_000, "million"),
    (1_000, "thousand"),
];

/// Longer digit strings (phone numbers, serials) are read digit by digit.
const MAX_CARDINAL_DIGITS: usize = 15;

/// "1234" → one thousand two hundred thirty four.
pub fn cardinal(n: u64) -> Vec<&'static str> {
    let mut words = Vec::new();
    if n == 0 {
        words.push(ONES[0]);
        return words;
    }
    let mut rest = n;
    for (scale, name) in SCALES {
        if rest >= scale {
            below_thousand(rest / scale, &mut words);
            words.push(name);
            rest %= scale;
        }
    }
    below_thousand(rest, &mut words);
    words
}

fn below_thousand(n: u64, words: &mut Vec<&'static str>) {
    let (hundreds, rest) = (n / 100, n % 100);
    if hundreds > 0 {
        words.push(ONES[hundreds as usize]);
        words.push("hundred");
    }
    match rest {
        0 => {}
        1..=19 => words.push(ONES[rest as usize]),
        _ => {
            words.push(TENS[(rest / 10) as usize]);
            if rest % 10 > 0 {
                words.push(ONES[(rest % 10) as usize]);
            }
        }
    }
}

/// "21st" → twenty first.
pub fn ordinal(n: u64) -> Vec<&'static str> {
    let mut words = cardinal(n);
    if let Some(last) = words.last_mut() {
        *last = ordinal_word(last);
    }
    words
}

/// Every word a cardinal can end with is in the two tables.
fn ordinal_word(cardinal: &'static str) -> &'static str {
    const IRREGULAR: [(&str, &str); 20] = [
        ("zero", "zeroth"),
        ("one", "first"),
        ("two", "second"),
        ("three", "third"),
        ("four", "fourth"),
        ("five", "fifth"),
        ("six", "sixth"),
        ("seven", "seventh"),
        ("eight", "eighth"),
        ("nine", "ninth"),
        ("ten", "tenth"),
        ("eleven", "eleventh"),
        ("twelve", "twelfth"),
        ("hundred", "hundredth"),
        ("thousand", "thousandth"),
        ("million", "millionth"),
        ("billion", "billionth"),
        ("trillion", "trillionth"),
        ("twenty", "twentieth"),
        ("thirty", "thirtieth"),
    ];
    const TEENS_AND_TENS: [(&str, &str); 13] = [
        ("thirteen", "thirteenth"),
        ("fourteen", "fourteenth"),
        ("fifteen", "fifteenth"),
        ("sixteen", "sixteenth"),
        ("seventeen", "seventeenth"),
        ("eighteen", "eighteenth"),
        ("nineteen", "nineteenth"),
        ("forty", "fortieth"),
        ("fifty", "fiftieth"),
        ("sixty", "sixtieth"),
        ("seventy", "seventieth"),
        ("eighty", "eightieth"),
        ("ninety", "ninetieth"),
    ];
    IRREGULAR
        .iter()
        .chain(TEENS_AND_TENS.iter())
        .find(|(c, _)| *c == cardinal)
        .map_or(cardinal, |(_, o)| o)
}

/// "1984" → nineteen eighty four; "1900" → nineteen hundred; "2005" → two thousand five;
/// "2019" → twenty nineteen. Years are 1100–2099; others are read as cardinals.
pub fn year(n: u64) -> Vec<&'static str> {
    if !(1100..=2099).contains(&n) || (2000..=2009).contains(&n) {
        return cardinal(n);
    }
    let (century, rest) = (n / 100, n % 100);
    let mut words = cardinal(century);
    match rest {
        0 => words.push("hundred"),
        1..=9 => {
            words.push("oh");
            words.push(ONES[rest as usize]);
        }
        _ => words.extend(cardinal(rest)),
    }
    words
}

/// The spoken words of a numeric token, or `None` when it is not one: digits with optional
/// thousands commas ("12,000"), a decimal part ("3.14": three point one four), an ordinal suffix
/// ("2nd", "21st", "100th"). A four-digit number without commas is a year ("in 1984").
pub fn number_words(token: &str) -> Option<Vec<&'static str>> {
    let lower = token.to_ascii_lowercase();
    for suffix in ["st", "nd", "rd", "th"] {
        if let Some(digits) = lower.strip_suffix(suffix) {
            if is_digits(digits) && digits.len() <= MAX_CARDINAL_DIGITS {
                return Some(ordinal(digits.parse().ok()?));
            }
        }
    }
    let (whole, fraction) = match lower.split_once('.') {
        Some((w, f)) if is_digits(f) => (w, Some(f)),
        Some(_) => return None,
        None => (lower.as_str(), None),
    };
    let mut words = integer_words(whole)?;
    if let Some(fraction) = fraction {
        words.push("point");
        words.extend(fraction.bytes().map(|d| ONES[(d - b'0') as usize]));
    }
    Some(words)
}

fn integer_words(whole: &str) -> Option<Vec<&'static str>> {
    let grouped = whole.contains(',');
    if grouped && !is_grouped(whole) {
        return None;
    }
    let digits: String = whole.chars().filter(|c| *c != ',').collect();
    if !is_digits(&digits) {
        return None;
    }
    if digits.len() > MAX_CARDINAL_DIGITS || (digits.len() > 1 && digits.starts_with('0')) {
        return Some(
            digits
                .bytes()
                .map(|d| match d {
                    b'0' => "oh",
                    _ => ONES[(d - b'0') as usize],
                })
                .collect(),
        );
    }
    let n: u64 = digits.parse().ok()?;
    Some(if digits.len() == 4 && !grouped {
        year(n)
    } else {
        cardinal(n)
    })
}

fn is_digits(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// "1,234,567": a first group of 1–3 digits, then groups of exactly 3.
fn is_grouped(s: &str) -> bool {
    let mut groups = s.split(',');
    let first = groups.next().unwrap_or("");
    (1..=3).contains(&first.len())
        && is_digits(first)
        && groups.all(|g| g.len() == 3 && is_digits(g))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each token of `cases` is said as the words beside it.
    fn assert_said(cases: &[(&str, &str)]) {
        for &(token, words) in cases {
            let said = number_words(token).map(|w| w.join(" "));
            assert_eq!(said.as_deref(), Some(words), "{token}");
        }
    }

    #[test]
    fn cardinals() {
        assert_said(&[
            ("0", "zero"),
            ("7", "seven"),
            ("15", "fifteen"),
            ("40", "forty"),
            ("99", "ninety nine"),
            ("100", "one hundred"),
            ("305", "three hundred five"),
            ("12,000", "twelve thousand"),
            (
                "1,234,567",
                "one million two hundred thirty four thousand five hundred sixty seven",
            ),
            ("20000", "twenty thousand"),
        ]);
    }

    #[test]
    fn years() {
        assert_said(&[
            ("1984", "nineteen eighty four"),
            ("1900", "nineteen hundred"),
            ("1805", "eighteen oh five"),
            ("2005", "two thousand five"),
            ("2019", "twenty nineteen"),
            ("3000", "three thousand"),
            ("1,984", "one thousand nine hundred eighty four"),
        ]);
    }

    #[test]
    fn ordinals() {
        assert_said(&[
            ("1st", "first"),
            ("2nd", "second"),
            ("3RD", "third"),
            ("12th", "twelfth"),
            ("21st", "twenty first"),
            ("40th", "fortieth"),
            ("100th", "one hundredth"),
        ]);
    }

    #[test]
    fn decimals_and_digit_strings() {
        assert_said(&[
            ("3.14", "three point one four"),
            ("0.5", "zero point five"),
            ("007", "oh oh seven"),
            (
                "1234567890123456",
                "one two three four five six seven eight nine oh one two three four five six",
            ),
        ]);
    }

    #[test]
    fn not_numbers() {
        for token in ["", "abc", "1,23", "12a", "3.x", ",5", "1..2"] {
            assert_eq!(number_words(token), None, "{token}");
        }
    }
}
