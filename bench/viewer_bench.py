"""The viewer's targets (docs/performance.md#viewer), in headless chromium against `mocarc serve`:
- the catalogue of an archive, from a cold browser (fresh profile, empty cache), interactive:
  the first page listed and answering keys (the page's `mocarc:catalogue-ready` mark);
- a 10-minute clip (corpus frames joined) starts playing (`mocarc:playing`, the first frame drawn
  while playing) and never loads the whole clip;
- playback keeps time over 10 s at 1x (frames advanced against wall clock x fps), and the page's
  JS per painted frame (Performance API, measured in the frame loop).

  /usr/bin/python3 bench/viewer_bench.py --mocarc build/mocarc --corpus-db CORPUS.db \
      --corpus ../shared/corpus --work /tmp/viewer-bench [--json]

CORPUS.db: the whole corpus ingested (bench/corpus_at_1cm.sh MOCARC CORPUS OUT pga writes one);
not needed with --startup-only, which measures the 10-minute clip's start alone.
"""
import argparse
import json
import os
import statistics
import sys
import time
import urllib.parse

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'web'))
import webtest  # noqa: E402

from selenium.webdriver.common.by import By  # noqa: E402

LONG_CLIP_SOURCE = 'bandai1/dataset-1_walk_normal_002.bvh'
LONG_CLIP_SECONDS = 600


def join_frames(source, out, seconds):
    """A BVH of `seconds` made by repeating the frames of `source`."""
    text = open(source, encoding='latin-1').read()
    head, motion = text.split('MOTION', 1)
    lines = [l for l in motion.strip().splitlines()]
    frame_time = float(lines[1].split(':')[1])
    frames = [l for l in lines[2:] if l.strip()]
    count = int(round(seconds / frame_time))
    with open(out, 'w', encoding='latin-1') as f:
        f.write(head + 'MOTION\n' + f'Frames: {count}\n' + f'Frame Time: {lines[1].split(":")[1].strip()}\n')
        for i in range(count):
            f.write(frames[i % len(frames)] + '\n')
    return count


def mark(driver, name):
    entries = driver.execute_script(f"return performance.getEntriesByName('{name}').map(e => e.startTime)")
    return entries[0] if entries else None


def catalogue_cold(server, runs):
    times = []
    for _ in range(runs):
        driver = webtest.browser()
        try:
            driver.get(server.url + '/ui/')
            webtest.wait_for(lambda: mark(driver, 'mocarc:catalogue-ready') is not None, 20, 'the catalogue')
            times.append(mark(driver, 'mocarc:catalogue-ready'))
            rows = len(driver.find_elements(By.CSS_SELECTOR, '#clip-rows tr[data-id]'))
            total = int(driver.find_element(By.ID, 'summary').get_attribute('data-total'))
        finally:
            webtest.close(driver)
    return {'runs_ms': [round(t, 1) for t in times], 'median_ms': round(statistics.median(times), 1),
            'max_ms': round(max(times), 1), 'rows': rows, 'clips': total}


STARTUP_MARKS = ['mocarc:app', 'mocarc:player-module', 'mocarc:record', 'mocarc:view-ready', 'mocarc:first-frames',
                 'mocarc:playing']


def startup(server, clip, runs):
    """Opens the clip's player `runs` times, each in a cold browser; the page's startup marks
    (ms after navigation) of each run, and the median of the first frame drawn while playing."""
    breakdown = []
    for _ in range(runs):
        driver = webtest.browser()
        try:
            driver.get(server.url + '/ui/clips/' + str(clip['id']))
            webtest.wait_for(lambda: mark(driver, 'mocarc:playing') is not None, 20, 'playback')
            breakdown.append({name.split(':')[1]: round(mark(driver, name), 1) for name in STARTUP_MARKS
                              if mark(driver, name) is not None})
        finally:
            webtest.close(driver)
    starts = [b['playing'] for b in breakdown]
    return {'runs': breakdown, 'median_ms': round(statistics.median(starts), 1), 'max_ms': round(max(starts), 1)}


def playback(server, clip, seconds=10.0):
    driver = webtest.browser()
    try:
        driver.get(server.url + '/ui/clips/' + urllib.parse.quote(clip['name']))
        webtest.wait_for(lambda: mark(driver, 'mocarc:playing') is not None, 20, 'playback')
        start_ms = mark(driver, 'mocarc:playing')
        time.sleep(1.0)
        driver.execute_script('window.__mocarc.resetStats()')
        f0, t0 = driver.execute_script('return [window.__mocarc.frame, performance.now()]')
        time.sleep(seconds)
        f1, t1, stats, stream = driver.execute_script(
            'return [window.__mocarc.frame, performance.now(), window.__mocarc.stats, window.__mocarc.stream]')
        fps = 1.0 / clip['frame_time_s']
        expected = (t1 - t0) / 1000.0 * fps
        return {
            'clip': f"{clip['collection']}/{clip['name']}", 'frames': clip['frames'], 'fps': round(fps, 3),
            'start_ms': round(start_ms, 1),
            'wall_s': round((t1 - t0) / 1000.0, 3), 'frames_advanced': f1 - f0, 'frames_expected': round(expected, 1),
            'timing_error_pct': round(100.0 * (f1 - f0 - expected) / expected, 2),
            'painted': stats['painted'], 'painted_per_s': round(stats['painted'] / ((t1 - t0) / 1000.0), 1),
            'js_ms_per_painted_frame': round(stats['jsMs'] / max(1, stats['painted']), 3),
            'js_ms_max': round(stats['jsMaxMs'], 3),
            'frames_fetched': stream['framesFetched'], 'bytes_fetched': stream['bytesFetched'],
            'peak_chunks': stream['peakChunks'], 'max_chunks': stream['maxChunks'],
            'chunk_frames': stream['chunkFrames'], 'transport': stream['transport'],
            'console_errors': len(webtest.console_errors(driver)),
        }
    finally:
        webtest.close(driver)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--mocarc', required=True)
    parser.add_argument('--corpus-db', help='the whole corpus ingested; not needed with --startup-only')
    parser.add_argument('--corpus', required=True)
    parser.add_argument('--work', required=True)
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--json', action='store_true')
    parser.add_argument('--startup-only', action='store_true',
                        help="only the 10-minute clip's startup, --runs times, with its marks")
    parser.add_argument('--web-root', help="serve this built page (web/build.mjs's output) instead")
    args = parser.parse_args()
    if not args.startup_only and not args.corpus_db:
        parser.error('--corpus-db is needed unless --startup-only is given')
    extra = ['--web-root', args.web_root] if args.web_root else []
    os.makedirs(args.work, exist_ok=True)
    long_db = os.path.join(args.work, 'long.db')
    if not os.path.exists(long_db):
        bvh = os.path.join(args.work, 'long_walk.bvh')
        join_frames(os.path.join(args.corpus, LONG_CLIP_SOURCE), bvh, LONG_CLIP_SECONDS)
        webtest.run(args.mocarc, 'ingest', '--db', long_db, '--collection', 'long', '--units', 'cm',
                    '--tolerance', '1cm', bvh)
    results = {}
    if args.startup_only:
        server = webtest.Server(args.mocarc, long_db, *extra)
        try:
            results['startup_10min'] = startup(server, server.json('/clips')['clips'][0], args.runs)
        finally:
            server.stop()
        print(json.dumps(results, indent=2 if args.json else None))
        return
    server = webtest.Server(args.mocarc, args.corpus_db, *extra)
    try:
        results['catalogue_cold'] = catalogue_cold(server, args.runs)
        clips = server.json('/clips?sort=-frames&limit=400')['clips']
        fast = [c for c in clips if abs(1.0 / c['frame_time_s'] - 120) < 1]
        results['playback_120fps'] = playback(server, fast[0])
    finally:
        server.stop()
    server = webtest.Server(args.mocarc, long_db, *extra)
    try:
        long_clip = server.json('/clips')['clips'][0]
        results['startup_10min'] = startup(server, long_clip, args.runs)
        results['playback_10min'] = playback(server, long_clip)
    finally:
        server.stop()
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for name, figures in results.items():
            print(name, json.dumps(figures))


if __name__ == '__main__':
    main()
