/* Lip-syncs an audio file with libmouthpiece's streaming API, pushing it in 10 ms blocks as a
 * microphone would deliver them, and prints the cues as `mouthpiece sync FILE` prints them
 * (Rhubarb TSV). With --offline it asks the library for the whole file's cue file instead;
 * with --dialog SCRIPT.txt it asks for it in transcript mode, as `mouthpiece sync --dialog`;
 * with --recognise for the cue file of phone recognition, as `mouthpiece sync FILE` writes it.
 *
 *   cc sync.c $(pkg-config --cflags --libs mouthpiece) -o sync && ./sync clip.flac
 *   ./sync --dialog clip.txt clip.flac
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mouthpiece.h>

#define FPS 24

static int fail(void) {
    fprintf(stderr, "error: %s\n", mp_last_error());
    return 1;
}

/* The file name without its folders, as `mouthpiece sync` records it. */
static const char *file_name(const char *path) {
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* Moves the engine's pending events into the track; prints each change of viseme. */
static MpStatus drain(MpEngine *engine, MpTrack *track, uint32_t *shown) {
    MpEvent events[16];
    size_t n;
    while ((n = mp_engine_pull(engine, events, 16)) > 0) {
        for (size_t i = 0; i < n; i++) {
            if (events[i].viseme != *shown) {
                *shown = events[i].viseme;
                fprintf(stderr, "%8.3f s  %s\n", events[i].time,
                        mp_viseme_name(events[i].viseme, MP_VISEME_SET_CH12));
            }
            MpStatus status = mp_track_push(track, &events[i]);
            if (status != MP_STATUS_OK) return status;
        }
    }
    return MP_STATUS_OK;
}

static int offline(const char *path) {
    char *tsv = NULL;
    if (mp_sync_file(NULL, path, FPS, MP_VISEME_SET_CH12, MP_CUE_FORMAT_TSV, &tsv) != MP_STATUS_OK)
        return fail();
    fputs(tsv, stdout);
    mp_string_free(tsv);
    return 0;
}

/* Phone recognition, the command line's default for files (no script: NULL). */
static int recognised(const char *path) {
    char *tsv = NULL;
    if (mp_sync_file_recognised(path, NULL, FPS, MP_VISEME_SET_CH12, MP_CUE_FORMAT_TSV, &tsv,
                                NULL) != MP_STATUS_OK)
        return fail();
    fputs(tsv, stdout);
    mp_string_free(tsv);
    return 0;
}

/* The whole of the file at `path` as a NUL-terminated string (NULL if it cannot be read). */
static char *read_text(const char *path) {
    FILE *file = fopen(path, "rb");
    if (!file) return NULL;
    size_t size = 0, used = 0;
    char *text = NULL;
    for (;;) {
        if (used + 4096 + 1 > size) {
            size = 2 * size + 4096 + 1;
            char *grown = realloc(text, size);
            if (!grown) break;
            text = grown;
        }
        size_t n = fread(text + used, 1, size - used - 1, file);
        used += n;
        if (n == 0) {
            text[used] = '\0';
            fclose(file);
            return text;
        }
    }
    free(text);
    fclose(file);
    return NULL;
}

/* Transcript mode: the script's text to mp_sync_file_dialog; its warnings to stderr. */
static int dialog(const char *script_path, const char *path) {
    char *script = read_text(script_path);
    if (!script) {
        fprintf(stderr, "error: cannot read the script %s\n", script_path);
        return 1;
    }
    char *tsv = NULL, *warnings = NULL;
    MpStatus status = mp_sync_file_dialog(NULL, path, script, FPS, MP_VISEME_SET_CH12,
                                          MP_CUE_FORMAT_TSV, &tsv, &warnings);
    free(script);
    if (status != MP_STATUS_OK) return fail();
    for (const char *line = warnings; *line;) { /* one warning a line */
        const char *end = strchr(line, '\n');
        size_t len = end ? (size_t)(end - line) : strlen(line);
        fprintf(stderr, "warning: %.*s\n", (int)len, line);
        line += len + (end != NULL);
    }
    fputs(tsv, stdout);
    mp_string_free(warnings);
    mp_string_free(tsv);
    return 0;
}

static int streaming(const char *path) {
    MpAudio audio = {0};
    MpEngine *engine = NULL;
    MpTrack *track = NULL;
    char *tsv = NULL;
    uint32_t shown = MP_NUM_VISEMES; /* none yet */
    int rc = 1;

    if (mp_audio_load(path, &audio) != MP_STATUS_OK) goto done;
    if (mp_engine_new(NULL, audio.sample_rate, FPS, &engine) != MP_STATUS_OK) goto done;
    if (mp_track_new(MP_VISEME_SET_CH12, &track) != MP_STATUS_OK) goto done;
    fprintf(stderr, "libmouthpiece %s: %.2f s of audio, latency %.1f ms\n", mp_version(),
            audio.duration, mp_engine_latency_ms(engine));

    const size_t block = audio.sample_rate / 100; /* 10 ms */
    for (size_t at = 0; at < audio.len; at += block) {
        size_t n = audio.len - at < block ? audio.len - at : block;
        if (mp_engine_push_f32(engine, audio.samples + at, n) != MP_STATUS_OK) goto done;
        if (drain(engine, track, &shown) != MP_STATUS_OK) goto done;
    }
    if (mp_engine_finish(engine) != MP_STATUS_OK) goto done;
    if (drain(engine, track, &shown) != MP_STATUS_OK) goto done;

    if (mp_track_write(track, audio.duration, file_name(path), MP_CUE_FORMAT_TSV, FPS, &tsv) !=
        MP_STATUS_OK)
        goto done;
    fputs(tsv, stdout);
    rc = 0;
done:
    if (rc != 0) fail();
    mp_string_free(tsv);
    mp_track_free(track);
    mp_engine_free(engine);
    mp_audio_free(&audio);
    return rc;
}

int main(int argc, char **argv) {
    if (argc == 3 && strcmp(argv[1], "--offline") == 0) return offline(argv[2]);
    if (argc == 3 && strcmp(argv[1], "--recognise") == 0) return recognised(argv[2]);
    if (argc == 4 && strcmp(argv[1], "--dialog") == 0) return dialog(argv[2], argv[3]);
    if (argc == 2) return streaming(argv[1]);
    fprintf(stderr, "usage: %s [--offline | --recognise | --dialog SCRIPT.txt] AUDIO_FILE\n",
            argv[0]);
    return 2;
}
