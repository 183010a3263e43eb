//! Which recordings carry a track, and which pairs get aligned.
//!
//! The paper's protocol: an animator lip-syncs one recording of each sentence; every other
//! recording of that sentence by a speaker of the same gender receives the track. Cross-gender
//! pairs are planned only on request ([`PlanOptions::cross_gender`]), to measure how much worse
//! they are: formants and pitch differ most across genders, so the MFCC distance is least
//! reliable there.

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use mouthpiece_io::corpus::CorpusItem;

use crate::AugmentError;

/// Which corpus items are references (carry the track that is transferred).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReferenceSpec {
    /// Every labelled recording (validation: every pair of speakers).
    All,
    /// Every recording of these speakers.
    Speakers(Vec<String>),
    /// These recordings, by corpus-relative path without extension (`train/SF1/100001`).
    Recordings(HashSet<String>),
}

impl ReferenceSpec {
    /// `all`, a comma-separated speaker list (`SF1,SM1`), or `@FILE`: one recording per line,
    /// as its corpus-relative path with or without the audio extension (`#` starts a comment).
    pub fn parse(spec: &str) -> Result<ReferenceSpec, AugmentError> {
        let spec = spec.trim();
        if spec.eq_ignore_ascii_case("all") {
            return Ok(ReferenceSpec::All);
        }
        if let Some(file) = spec.strip_prefix('@') {
            let text =
                std::fs::read_to_string(file).map_err(|error| AugmentError::ReferenceList {
                    file: file.to_string(),
                    error,
                })?;
            return Ok(ReferenceSpec::Recordings(parse_list(&text)));
        }
        let speakers: Vec<String> = spec
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        if speakers.is_empty() {
            return Err(AugmentError::EmptyReferenceSpec);
        }
        Ok(ReferenceSpec::Speakers(speakers))
    }

    /// Whether `item` is one of the reference recordings.
    pub fn is_reference(&self, item: &CorpusItem) -> bool {
        match self {
            ReferenceSpec::All => true,
            ReferenceSpec::Speakers(s) => s.contains(&item.speaker),
            ReferenceSpec::Recordings(set) => set.contains(&rel_key(&item.rel)),
        }
    }
}

fn parse_list(text: &str) -> HashSet<String> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let p = Path::new(l);
            let is_audio = p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                mouthpiece_io::corpus::AUDIO_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str())
            });
            rel_key(&if is_audio {
                p.with_extension("")
            } else {
                p.into()
            })
        })
        .collect()
}

/// A relative path as a `/`-separated key.
pub fn rel_key(rel: &Path) -> String {
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// How pairs are chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanOptions {
    /// Also pair speakers of different gender.
    pub cross_gender: bool,
    /// Let references receive other references' tracks too (validation only: for writing
    /// labels a reference keeps its own).
    pub reference_targets: bool,
}

/// One alignment to make: indices into the corpus items.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pair {
    /// The reference recording (its track is transferred).
    pub reference: usize,
    /// The target recording (it receives the track).
    pub target: usize,
    /// Both genders known and equal, or both unknown (a corpus without genders is one group).
    pub same_gender: bool,
}

/// Every (reference, target) pair of the same sentence and different speakers, same gender
/// unless `cross_gender`; in item order.
pub fn plan_pairs(items: &[CorpusItem], spec: &ReferenceSpec, opts: PlanOptions) -> Vec<Pair> {
    let mut by_sentence: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (k, item) in items.iter().enumerate() {
        by_sentence.entry(&item.sentence).or_default().push(k);
    }
    // Recordings without labels have no track to give.
    let is_ref: Vec<bool> = items
        .iter()
        .map(|i| spec.is_reference(i) && !crate::unlabelled::is_unlabelled(i))
        .collect();
    let mut pairs = Vec::new();
    for group in by_sentence.values() {
        for &r in group.iter().filter(|&&r| is_ref[r]) {
            for &t in group {
                let (a, b) = (&items[r], &items[t]);
                if a.speaker == b.speaker || (is_ref[t] && !opts.reference_targets) {
                    continue;
                }
                let same_gender = a.gender == b.gender;
                if same_gender || opts.cross_gender {
                    pairs.push(Pair {
                        reference: r,
                        target: t,
                        same_gender,
                    });
                }
            }
        }
    }
    pairs.sort_by_key(|p| (p.target, p.reference));
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use mouthpiece_io::corpus::LabelKind;

    fn item(speaker: &str, gender: char, sentence: &str) -> CorpusItem {
        CorpusItem {
            audio: format!("{speaker}/{sentence}.flac").into(),
            labels: format!("{speaker}/{sentence}.TextGrid").into(),
            label_kind: LabelKind::TextGrid,
            rel: format!("{speaker}/{sentence}").into(),
            speaker: speaker.into(),
            gender: Some(gender),
            sentence: sentence.into(),
        }
    }

    fn corpus() -> Vec<CorpusItem> {
        let mut v = Vec::new();
        for s in ["1", "2"] {
            for (spk, g) in [("SF1", 'F'), ("TF1", 'F'), ("SM1", 'M'), ("TM1", 'M')] {
                v.push(item(spk, g, s));
            }
        }
        v.push(item("TF2", 'F', "3")); // no reference reads sentence 3
        v
    }

    #[test]
    fn same_gender_pairs_only_by_default() {
        let items = corpus();
        let spec = ReferenceSpec::parse("SF1,SM1").unwrap();
        let pairs = plan_pairs(&items, &spec, PlanOptions::default());
        let names: Vec<(String, String)> = pairs
            .iter()
            .map(|p| {
                (
                    rel_key(&items[p.reference].rel),
                    rel_key(&items[p.target].rel),
                )
            })
            .collect();
        assert_eq!(
            names,
            [
                ("SF1/1", "TF1/1"),
                ("SM1/1", "TM1/1"),
                ("SF1/2", "TF1/2"),
                ("SM1/2", "TM1/2")
            ]
            .map(|(a, b)| (a.to_string(), b.to_string()))
        );
        assert!(pairs.iter().all(|p| p.same_gender));
    }

    #[test]
    fn cross_gender_and_reference_targets_on_request() {
        let items = corpus();
        let spec = ReferenceSpec::parse("SF1,SM1").unwrap();
        let cross = PlanOptions {
            cross_gender: true,
            ..PlanOptions::default()
        };
        assert_eq!(plan_pairs(&items, &spec, cross).len(), 8);
        let all = PlanOptions {
            cross_gender: true,
            reference_targets: true,
        };
        // SF1 ↔ SM1 added in both directions, for both sentences.
        assert_eq!(plan_pairs(&items, &spec, all).len(), 12);
        let every = plan_pairs(&items, &ReferenceSpec::All, all);
        assert_eq!(every.len(), 2 * 4 * 3);
    }

    #[test]
    fn list_files_name_recordings() {
        let set = parse_list("SF1/1.flac\n# comment\n SM1/2 \n\n");
        assert!(set.contains("SF1/1") && set.contains("SM1/2") && set.len() == 2);
    }
}
