//! The whole `mouthpiece train` pipeline on the LibriVox fixture clips (forced-aligned
//! TextGrids): deterministic model bytes, provenance, the feature cache, and bad files rejected
//! by name while the rest train.

use std::path::{Path, PathBuf};

use mouthpiece_core::animator::AnimatorStyle;
use mouthpiece_core::{Model, ModelOutputs};
use mouthpiece_train::{run, Recipe, TrainJob, TrainReport};
use tempfile::TempDir;

/// The LibriVox fixture corpus and an empty scratch folder (removed when dropped).
struct Fixture {
    corpus: PathBuf,
    dir: TempDir,
}

impl Fixture {
    /// A tiny recipe's job on the corpus for `epochs` epochs, written to `NAME.safetensors` in
    /// the scratch folder.
    fn job(&self, name: &str, epochs: usize) -> TrainJob {
        job(&self.corpus, self.model_path(name), epochs)
    }

    /// `NAME.safetensors` in the scratch folder.
    fn model_path(&self, name: &str) -> PathBuf {
        self.dir.path().join(format!("{name}.safetensors"))
    }

    /// A corpus in the scratch folder (returned: its speaker folder `spk`) with these clips and
    /// their TextGrids.
    fn corpus_of(&self, stems: &[&str]) -> PathBuf {
        self.corpus_in("corpus", stems)
    }

    /// [`Fixture::corpus_of`] in the scratch folder's `name/`, for a second corpus beside it.
    fn corpus_in(&self, name: &str, stems: &[&str]) -> PathBuf {
        let corpus = self.dir.path().join(name).join("spk");
        std::fs::create_dir_all(&corpus).unwrap();
        for stem in stems {
            for ext in ["flac", "TextGrid"] {
                let name = format!("{stem}.{ext}");
                std::fs::copy(self.corpus.join(&name), corpus.join(&name)).unwrap();
            }
        }
        corpus
    }
}

/// The fixture, or `None` with a note where the fixtures are absent.
fn setup() -> Option<Fixture> {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/librivox");
    if !corpus.join("austen-0870.flac").is_file() {
        eprintln!("skipped: fixtures/librivox is absent");
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    Some(Fixture { corpus, dir })
}

/// A tiny recipe's job on `corpus` for `epochs` epochs, written to `output`.
fn job(corpus: &Path, output: PathBuf, epochs: usize) -> TrainJob {
    TrainJob {
        corpora: vec![corpus.to_path_buf()],
        unlabelled: Vec::new(),
        val_corpora: Vec::new(),
        speakers: Vec::new(),
        val_speakers: Vec::new(),
        manifest: None,
        recipe: Recipe {
            name: "tiny".into(),
            hidden: 8,
            batch_size: 2,
            learning_rate: 0.01,
            ..Recipe::paper()
        },
        epochs: Some(epochs),
        seed: 1,
        threads: 1,
        output,
        resume: false,
        init: None,
        teachers: Vec::new(),
        style: AnimatorStyle::Default,
        outputs: ModelOutputs::Visemes,
        cache: None,
        past_only_deltas: false,
        keep_epochs: false,
    }
}

/// A text entry of `model`'s provenance.
fn provenance_text<'a>(model: &'a Model, key: &str) -> &'a str {
    let entry = model.metadata().provenance[key].as_str();
    entry.unwrap_or_else(|| panic!("no provenance text {key:?}"))
}

fn train(job: &TrainJob) -> (TrainReport, Vec<u8>) {
    let report = run(job, &mut mouthpiece_train::trainer::Silent).unwrap();
    let bytes = std::fs::read(&job.output).unwrap();
    (report, bytes)
}

#[test]
fn fixture_training_is_deterministic_and_documented() {
    let Some(fx) = setup() else {
        return;
    };
    let (report, a) = train(&fx.job("a", 2));
    let (_, b) = train(&fx.job("b", 2));
    assert_eq!(
        a, b,
        "same seed, same data: the model bytes must be identical"
    );

    // Five clips: one is held out for validation.
    assert_eq!((report.train.files, report.validation.files), (4, 1));
    assert_eq!(report.history.len(), 2);
    assert!(report
        .history
        .iter()
        .all(|r| r.train_loss.is_finite() && r.val_loss.is_finite()));
    let model = Model::from_bytes(&a).unwrap();
    assert_eq!((model.metadata().hidden, model.shift()), (8, 6));
    let p = &model.metadata().provenance;
    assert!(p["labels"].as_str().unwrap().contains("not hand animation"));
    assert_eq!(p["data"]["files"], 4);
    assert_eq!(p["data"]["roots"], serde_json::json!(["librivox"]));
    assert_eq!(p["recipe"]["name"], "tiny");
    assert!(p.get("licence").is_none(), "no VCC2016 data was used");
}

#[test]
fn cached_features_give_the_same_model() {
    let Some(fx) = setup() else {
        return;
    };
    let mut j = fx.job("plain", 1);
    let (_, plain) = train(&j);
    j.cache = Some(fx.dir.path().join("cache"));
    j.output = fx.model_path("cold");
    let (cold_report, cold) = train(&j);
    j.output = fx.model_path("warm");
    let (warm_report, warm) = train(&j);
    assert_eq!(cold_report.train.cache_hits, 0);
    assert_eq!(
        warm_report.train.cache_hits + warm_report.validation.cache_hits,
        5
    );
    assert_eq!(plain, cold);
    assert_eq!(plain, warm);
}

/// Lines the run reports, kept.
struct Lines(Vec<String>);
impl mouthpiece_train::trainer::Observer for Lines {
    fn info(&mut self, line: &str) {
        self.0.push(line.to_string());
    }
}

/// A run's weights do not depend on what the cache holds: a cache filled by a run on more
/// recordings (other babble) serves its clean features and the copies made of one recording
/// alone, but not its babble copies.
#[test]
fn a_cache_filled_by_another_training_set_gives_the_same_model() {
    let Some(fx) = setup() else {
        return;
    };
    let job_on = |corpus: &Path, name: &str, cache: Option<PathBuf>| {
        let mut j = job(corpus, fx.model_path(name), 1);
        j.recipe.augment = mouthpiece_perturb::AugmentSpec::parse("noise,copies=8").unwrap();
        j.cache = cache;
        j
    };
    let cache = fx.dir.path().join("cache");
    let more = fx.corpus_in(
        "more",
        &["austen-0870", "austen-0880", "austen-0890", "austen-0920"],
    );
    let fewer = fx.corpus_in("fewer", &["austen-0870", "austen-0880", "austen-0890"]);
    train(&job_on(&more, "more", Some(cache.clone())));
    let mut lines = Lines(Vec::new());
    run(&job_on(&fewer, "warm", Some(cache)), &mut lines).unwrap();
    let warm = std::fs::read(fx.model_path("warm")).unwrap();
    let (_, uncached) = train(&job_on(&fewer, "uncached", None));
    assert_eq!(warm, uncached);
    let copies = lines
        .0
        .iter()
        .find(|l| l.starts_with("augmentation:"))
        .unwrap();
    assert!(!copies.contains("(0 from the feature cache)"), "{copies}");
    assert!(!copies.contains("(24 from the feature cache)"), "{copies}");
}

#[test]
fn bad_files_are_rejected_by_name_and_the_rest_train() {
    let Some(fx) = setup() else {
        return;
    };
    let corpus = fx.corpus_of(&["austen-0870", "austen-0880", "austen-0890"]);
    // Not audio, labels present; labels of another, longer file; audio without labels.
    std::fs::write(corpus.join("garbage.flac"), b"definitely not flac").unwrap();
    for (from, to) in [
        ("austen-0870.TextGrid", "garbage.TextGrid"),
        ("austen-0880.flac", "mismatch.flac"),
        ("austen-0870.TextGrid", "mismatch.TextGrid"),
        ("austen-0920.flac", "unlabelled.flac"),
    ] {
        std::fs::copy(fx.corpus.join(from), corpus.join(to)).unwrap();
    }

    let mut j = job(&fx.dir.path().join("corpus"), fx.model_path("m"), 1);
    j.val_corpora = vec![fx.corpus.join("austen-0930.flac")];
    let (report, _) = train(&j);
    assert_eq!(report.train.files, 3);
    assert_eq!(report.train.speakers.get("spk"), Some(&3));
    let reason = |stem: &str| {
        report
            .train
            .rejected
            .iter()
            .find(|r| r.path.file_stem().unwrap() == stem)
            .map(|r| r.reason.clone())
            .unwrap_or_else(|| panic!("{stem} not rejected: {:?}", report.train.rejected))
    };
    assert!(!reason("garbage").is_empty());
    assert!(
        reason("mismatch").contains("cover"),
        "{}",
        reason("mismatch")
    );
    assert!(reason("unlabelled").contains("label"));
    assert_eq!(report.validation.files, 1);
}

#[test]
fn resumed_run_writes_the_same_model_as_a_straight_run() {
    let Some(fx) = setup() else {
        return;
    };
    let (_, straight) = train(&fx.job("straight", 2));
    let mut j = fx.job("resumed", 1);
    train(&j);
    j.epochs = Some(2);
    j.resume = true;
    let (report, resumed) = train(&j);
    assert_eq!(report.history.len(), 2);
    assert_eq!(straight, resumed);

    j.output = fx.model_path("never-trained");
    let err = run(&j, &mut mouthpiece_train::trainer::Silent)
        .unwrap_err()
        .to_string();
    assert!(err.contains("no checkpoint"), "{err}");
}

#[test]
fn init_fine_tunes_keeping_features_normalisation_and_size() {
    let Some(fx) = setup() else {
        return;
    };
    let j = fx.job("base", 1);
    let (_, base) = train(&j);
    let base = Model::from_bytes(&base).unwrap();
    let mut tune = fx.job("tuned", 1);
    tune.init = Some(j.output.clone());
    // The recipe asks for another size; the initial model's wins.
    tune.recipe.hidden = 16;
    let (_, tuned) = train(&tune);
    let tuned = Model::from_bytes(&tuned).unwrap();
    assert_eq!(tuned.metadata().hidden, 8);
    assert_eq!(tuned.norm_mean(), base.norm_mean());
    assert_eq!(tuned.norm_std(), base.norm_std());
    assert_eq!(tuned.metadata().features, base.metadata().features);
    assert_ne!(tuned.weights(), base.weights());
    let from = provenance_text(&tuned, "fine_tuned_from");
    assert!(from.contains("base.safetensors"), "{from}");
}

#[test]
fn phone_targets_make_a_phone_model() {
    let Some(fx) = setup() else {
        return;
    };
    let mut j = fx.job("phones", 1);
    j.outputs = ModelOutputs::Phones;
    // The viseme decision's bias has no meaning for phones: left out.
    j.recipe.closed_lips_bias = 1.0;
    let (report, bytes) = train(&j);
    assert_eq!(report.train.files, 4);
    let model = Model::from_bytes(&bytes).unwrap();
    assert_eq!(model.outputs(), ModelOutputs::Phones);
    assert_eq!(model.weights().classes, 40);
    assert_eq!(model.metadata().closed_lips_bias, 0.0);
    let description = provenance_text(&model, "description");
    assert!(description.contains("phone model"), "{description}");
}

#[test]
fn the_closed_lips_bias_goes_into_the_decision_not_the_weights() {
    let Some(fx) = setup() else {
        return;
    };
    let plain = Model::from_bytes(&train(&fx.job("plain", 1)).1).unwrap();
    let mut j = fx.job("biased", 1);
    j.recipe.closed_lips_bias = 1.0;
    let biased = Model::from_bytes(&train(&j).1).unwrap();
    assert_eq!(biased.metadata().closed_lips_bias, 1.0);
    assert_eq!(plain.metadata().closed_lips_bias, 0.0);
    assert_eq!(biased.weights(), plain.weights());
    assert_eq!(
        biased.metadata().provenance["recipe"]["closed_lips_bias"],
        1.0
    );
    j.recipe.closed_lips_bias = 7.0;
    let err = run(&j, &mut mouthpiece_train::trainer::Silent).unwrap_err();
    assert!(err.to_string().contains("closed_lips_bias"), "{err}");
}

#[test]
fn an_auxiliary_phone_loss_trains_phones_and_exports_the_visemes_alone() {
    let Some(fx) = setup() else {
        return;
    };
    let (_, plain) = train(&fx.job("plain", 1));
    let mut aux = fx.job("aux", 2);
    aux.recipe.phone_loss = 0.5;
    let (report, bytes) = train(&aux);
    let model = Model::from_bytes(&bytes).unwrap();
    assert_eq!(model.outputs(), ModelOutputs::Visemes);
    assert_eq!(model.weights().classes, 12);
    assert_eq!(model.weights().output_weight.len(), 12 * 8);
    // The phones changed what was learnt.
    assert_ne!(
        model.weights(),
        Model::from_bytes(&plain).unwrap().weights()
    );
    let recipe = &model.metadata().provenance["recipe"];
    assert_eq!(recipe["phone_loss"], 0.5);
    // A resumed run carries the auxiliary head through its checkpoint.
    let mut resumed = fx.job("aux-resumed", 1);
    resumed.recipe.phone_loss = 0.5;
    train(&resumed);
    resumed.epochs = Some(2);
    resumed.resume = true;
    assert_eq!(train(&resumed).1, bytes);
    assert_eq!(report.history.len(), 2);
    // A phone model has nothing to add.
    let mut phones = fx.job("p", 1);
    (phones.outputs, phones.recipe.phone_loss) = (ModelOutputs::Phones, 0.5);
    let err = run(&phones, &mut mouthpiece_train::trainer::Silent).unwrap_err();
    assert!(
        err.to_string().contains("phone_loss needs viseme outputs"),
        "{err}"
    );
}

#[test]
fn a_teacher_takes_its_share_of_the_targets_and_is_named_in_the_provenance() {
    let Some(fx) = setup() else {
        return;
    };
    let (_, plain) = train(&fx.job("plain", 1));
    let mut student = fx.job("student", 1);
    (student.teachers, student.recipe.distill) = (vec![fx.model_path("plain")], 0.5);
    let (_, bytes) = train(&student);
    let model = Model::from_bytes(&bytes).unwrap();
    assert_ne!(
        model.weights(),
        Model::from_bytes(&plain).unwrap().weights()
    );
    let provenance = &model.metadata().provenance;
    assert_eq!(provenance["recipe"]["distill"], 0.5);
    let named = provenance["teachers"][0].as_str().unwrap();
    assert!(named.starts_with("plain.safetensors ("), "{named}");
    // Deterministic like any run.
    assert_eq!(train(&student).1, bytes);

    let refused = |job: &TrainJob, why: &str| {
        let err = run(job, &mut mouthpiece_train::trainer::Silent).unwrap_err();
        assert!(err.to_string().contains(why), "{err}");
    };
    let mut no_share = student.clone();
    no_share.recipe.distill = 0.0;
    refused(&no_share, "takes no share of the targets from teachers");
    // Without a teacher the share is unused: the plain model's weights.
    let mut no_teacher = fx.job("no-teacher", 1);
    no_teacher.recipe.distill = 0.5;
    assert_eq!(
        Model::from_bytes(&train(&no_teacher).1).unwrap().weights(),
        Model::from_bytes(&plain).unwrap().weights()
    );
    let mut other_features = student.clone();
    other_features.past_only_deltas = true;
    refused(&other_features, "its features differ from the run's");
    let mut not_a_model = student.clone();
    not_a_model.teachers = vec![fx.corpus.join("austen-0870.flac")];
    refused(&not_a_model, "austen-0870.flac is not a usable model file");
    let mut phones = fx.job("phones", 1);
    phones.outputs = ModelOutputs::Phones;
    train(&phones);
    let mut phone_teacher = student.clone();
    phone_teacher.teachers = vec![fx.model_path("phones")];
    refused(&phone_teacher, "a teacher gives what the student learns");
    let mut phone_student = fx.job("phone-student", 1);
    phone_student.outputs = ModelOutputs::Phones;
    phone_student.recipe.distill = 0.5;
    phone_student.teachers = vec![fx.model_path("plain")];
    refused(&phone_student, "a teacher gives what the student learns");
    // A phone model learns from phone models: its targets take their 40 classes.
    phone_student.teachers = vec![fx.model_path("phones")];
    let taught = Model::from_bytes(&train(&phone_student).1).unwrap();
    assert_eq!(taught.outputs(), ModelOutputs::Phones);
    assert_ne!(
        taught.weights(),
        Model::from_bytes(&train(&phones).1).unwrap().weights()
    );
}

#[test]
fn files_without_phones_are_left_out_of_the_phone_loss_and_counted() {
    let Some(fx) = setup() else {
        return;
    };
    let corpus = fx.corpus_of(&["austen-0870", "austen-0880"]);
    // A Rhubarb track (no phones) over the length of a third file's phones.
    let phones = mouthpiece_io::corpus::read_phones(&fx.corpus.join("austen-0890.TextGrid"));
    let end = phones.unwrap().last().unwrap().end;
    std::fs::copy(
        fx.corpus.join("austen-0890.flac"),
        corpus.join("track.flac"),
    )
    .unwrap();
    let tsv = format!("0.00\tX\n0.40\tB\n0.80\tC\n1.20\tF\n{end:.2}\tX\n");
    std::fs::write(corpus.join("track.tsv"), tsv).unwrap();

    let mut j = job(&fx.dir.path().join("corpus"), fx.model_path("m"), 1);
    j.val_corpora = vec![fx.corpus.join("austen-0930.flac")];
    j.recipe.phone_loss = 0.5;
    let (report, _) = train(&j);
    assert_eq!(report.train.files, 3);
    let counted: Vec<&String> = report
        .train
        .warnings
        .iter()
        .filter(|w| w.contains("no phones tier"))
        .collect();
    assert_eq!(counted.len(), 1, "{:?}", report.train.warnings);
    assert!(counted[0].starts_with("1 of 3 files"), "{}", counted[0]);
}

/// A second run reads its teacher's soft targets from the cache and trains the same model as a
/// run without one; another teacher misses.
#[test]
fn a_teachers_soft_targets_are_cached_and_give_the_same_model() {
    let Some(fx) = setup() else {
        return;
    };
    train(&fx.job("teacher", 1));
    train(&fx.job("other-teacher", 2));
    let student = |name: &str, teacher: &str, cache: bool| {
        let mut j = fx.job(name, 1);
        (j.teachers, j.recipe.distill) = (vec![fx.model_path(teacher)], 0.5);
        j.cache = cache.then(|| fx.dir.path().join("cache"));
        j
    };
    let soft_targets_line = |job: &TrainJob| {
        let mut lines = Lines(Vec::new());
        run(job, &mut lines).unwrap();
        let line = lines.0.into_iter().find(|l| l.starts_with("soft targets:"));
        line.unwrap()
    };
    let (report, uncached) = train(&student("uncached", "teacher", false));
    let recordings = report.train.files;
    let line = soft_targets_line(&student("cold", "teacher", true));
    assert!(line.ends_with("(0 from the cache)"), "{line}");
    let line = soft_targets_line(&student("warm", "teacher", true));
    let all =
        format!("labelled the {recordings} training recordings and copies ({recordings} from");
    assert!(line.contains(&all), "{line}");
    for name in ["cold", "warm"] {
        assert_eq!(
            std::fs::read(fx.model_path(name)).unwrap(),
            uncached,
            "{name}"
        );
    }
    let line = soft_targets_line(&student("other", "other-teacher", true));
    assert!(line.ends_with("(0 from the cache)"), "{line}");
}

#[test]
fn unlabelled_audio_learns_from_the_teachers_alone() {
    let Some(fx) = setup() else {
        return;
    };
    train(&fx.job("teacher", 1));
    let labelled = fx.corpus_of(&["austen-0870", "austen-0880", "austen-0890"]);
    let unlabelled = fx.dir.path().join("voices");
    std::fs::create_dir_all(&unlabelled).unwrap();
    for stem in ["austen-0920", "austen-0930"] {
        let name = format!("{stem}.flac");
        std::fs::copy(fx.corpus.join(&name), unlabelled.join(&name)).unwrap();
    }
    let mut student = job(&labelled, fx.model_path("student"), 1);
    (student.teachers, student.recipe.distill) = (vec![fx.model_path("teacher")], 0.5);
    student.unlabelled = vec![unlabelled.clone()];
    let (report, bytes) = train(&student);
    assert_eq!(report.train.label_kinds.get("unlabelled"), Some(&2));
    assert!(report.train.roots.contains(&unlabelled));
    assert_eq!(train(&student).1, bytes, "deterministic");
    let mut without = student.clone();
    without.unlabelled.clear();
    assert_ne!(train(&without).1, bytes);
    // A label file beside unlabelled audio is not read: a wrong one changes nothing.
    std::fs::write(unlabelled.join("austen-0920.TextGrid"), "not a TextGrid").unwrap();
    assert_eq!(train(&student).1, bytes);

    let refused = |job: &TrainJob, why: &str| {
        let err = run(job, &mut mouthpiece_train::trainer::Silent).unwrap_err();
        assert!(err.to_string().contains(why), "{err}");
    };
    let mut no_teacher = student.clone();
    no_teacher.teachers.clear();
    refused(&no_teacher, "--unlabelled");
    let mut twice = student.clone();
    twice.unlabelled = vec![unlabelled.clone(), unlabelled.clone()];
    refused(&twice, "both named");
}

#[test]
fn teaching_from_the_clean_recordings_changes_the_copies_targets_alone() {
    let Some(fx) = setup() else {
        return;
    };
    train(&fx.job("teacher", 1));
    let taught = |name: &str, augment: &str, clean: bool| {
        let mut job = fx.job(name, 1);
        (job.teachers, job.recipe.distill) = (vec![fx.model_path("teacher")], 0.5);
        job.recipe.augment = mouthpiece_perturb::AugmentSpec::parse(augment).unwrap();
        job.recipe.teach_from_clean = clean;
        Model::from_bytes(&train(&job).1).unwrap().weights().clone()
    };
    assert_eq!(
        taught("as-heard", "none", false),
        taught("clean", "none", true),
        "without copies the teachers hear the same recordings"
    );
    let copies = "speed,noise,reverb,copies=2";
    assert_ne!(
        taught("copies-as-heard", copies, false),
        taught("copies-clean", copies, true)
    );
}
