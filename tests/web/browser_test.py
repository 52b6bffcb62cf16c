"""The page in a real browser: catalogue, player, search, report and errors, against `mocarc serve`
over a small archive built from tests/data. Screenshots go to --artifacts (docs/web.md).

  /usr/bin/python3 tests/web/browser_test.py --mocarc build/mocarc --data tests/data \
      --artifacts build/web-artifacts
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import webtest  # noqa: E402

from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import Select  # noqa: E402

CLIPS = ['02_01.bvh', 'dataset-1_dash_normal_001.bvh', 'dataset-1_walk_normal_002.bvh']
# A skeleton without body roles (docs/search.md), so without search features: /search refuses it.
NO_ROLES = 'fixtures/sinusoidal.bvh'

failures = []
passed = []


def check(name, ok, detail=''):
    (passed if ok else failures).append(name)
    print(f'{"ok  " if ok else "FAIL"} {name}{": " + detail if detail and not ok else ""}', flush=True)


def rows(driver):
    return driver.find_elements(By.CSS_SELECTOR, '#clip-rows tr[data-id]')


def test_catalogue(driver, server, listed, artifacts):
    driver.get(server.url + '/ui/')
    webtest.wait_for(lambda: len(rows(driver)) == len(listed), what='every clip in the catalogue')
    names = sorted(r.get_attribute('data-name') for r in rows(driver))
    check('catalogue lists the archive', names == sorted(c['name'] for c in listed), f'{names}')
    # Previews drawn (a canvas with ink in it).
    webtest.wait_for(lambda: driver.execute_script(
        "return [...document.querySelectorAll('canvas.strip')].every(c => {"
        " const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;"
        " for (let i = 3; i < d.length; i += 4) if (d[i]) return true; return false; })"),
        what='pose strips')
    driver.save_screenshot(os.path.join(artifacts, 'catalogue.png'))
    # `/` focuses the filter; typing narrows the list and the URL holds it.
    driver.find_element(By.TAG_NAME, 'body').send_keys('/')
    active = driver.switch_to.active_element
    check('/ focuses the filter', active.get_attribute('id') == 'filter')
    active.send_keys('dash')
    webtest.wait_for(lambda: len(rows(driver)) == 1, what='the filter to narrow the list')
    check('a filter narrows the list', [r.get_attribute('data-name') for r in rows(driver)] ==
          ['dataset-1_dash_normal_001'])
    check('the URL holds the filter', 'q=dash' in driver.current_url, driver.current_url)
    active.clear()
    active.send_keys('frames:..500')
    short = sorted(c['name'] for c in listed if c['frames'] <= 500)
    webtest.wait_for(lambda: sorted(r.get_attribute('data-name') for r in rows(driver)) == short,
                     what='the frame-count filter')
    check('a frame-count filter narrows the list', True)
    # Sorting by frames, descending, on the server.
    active.clear()
    webtest.wait_for(lambda: len(rows(driver)) == len(listed), what='the filter cleared')
    driver.find_element(By.CSS_SELECTOR, 'th[data-key="frames"]').click()
    by_frames = [c['name'] for c in sorted(listed, key=lambda c: -c['frames'])]
    webtest.wait_for(lambda: [r.get_attribute('data-name') for r in rows(driver)] == by_frames,
                     what='rows sorted by frames')
    check('columns sort', 'sort=-frames' in driver.current_url, driver.current_url)
    # Arrows and Enter open the selected clip.
    body = driver.find_element(By.TAG_NAME, 'body')
    body.send_keys(Keys.ARROW_DOWN)
    body.send_keys(Keys.ENTER)
    webtest.wait_for(lambda: '/ui/clips/' in driver.current_url, what='Enter to open a clip')
    # By id: a name may be in several collections.
    chosen = sorted(listed, key=lambda c: -c['frames'])[1]
    check('Enter opens the selected clip, by id', driver.current_url.endswith(f"/ui/clips/{chosen['id']}"),
          driver.current_url)
    webtest.wait_for(lambda: driver.find_elements(By.ID, 'clip-title'), what='the opened player')
    check('the opened player is that clip', driver.find_element(By.ID, 'clip-title').text == chosen['name'],
          driver.find_element(By.ID, 'clip-title').text)


def canvas_png(driver):
    return driver.find_element(By.CSS_SELECTOR, '#viewport canvas').screenshot_as_png


def test_player(driver, server, clip, artifacts):
    # Looping over the whole clip, so that it still plays when the test looks again.
    driver.get(server.url + '/ui/clips/' + urllib.parse.quote(clip['name']) +
               f'?from=0&to={clip["frames"]}&loop=1')
    webtest.wait_for(lambda: driver.execute_script('return window.__mocarc && window.__mocarc.playing'),
                     what='the player to start')
    # At a quarter speed (30 frames/s of a 120 fps clip) the loop does not come round while the
    # test takes its screenshots.
    Select(driver.find_element(By.ID, 'speed')).select_by_value('0.25')
    counter = driver.find_element(By.ID, 'frame-counter')
    first = canvas_png(driver)
    time.sleep(0.3)
    second = canvas_png(driver)
    check('playing changes the canvas', first != second)
    first_count = int(counter.text.split()[1])
    time.sleep(0.3)
    second_count = int(counter.text.split()[1])
    advance = (second_count - first_count) % clip['frames']
    check('the frame counter advances', 0 < advance < clip['frames'] // 2,
          f'{first_count} -> {second_count} at speed {driver.find_element(By.ID, "speed").get_attribute("value")}')
    driver.save_screenshot(os.path.join(artifacts, 'player.png'))
    # Scrub: pause, then press on the timeline at 70 % of its width (offsets are from its centre).
    driver.find_element(By.ID, 'play').click()
    check('the play button pauses', not driver.execute_script('return window.__mocarc.playing'))
    track = driver.find_element(By.CSS_SELECTOR, '.tl-track')
    width = track.size['width']
    ActionChains(driver).move_to_element_with_offset(track, int(width * 0.2), 0).click().perform()
    n = int(counter.text.split()[1])
    check('the scrub lands where it was asked', abs(n - 0.7 * clip['frames']) <= clip['frames'] * 0.02 + 1,
          f'frame {n} of {clip["frames"]}')
    webtest.wait_for(lambda: driver.execute_script('return window.__mocarc.drawnFrame') == n,
                     what=f'frame {n} to be drawn')
    drawn = driver.execute_script('return window.__mocarc.drawnPositions')
    doc = server.json(f'/clips/{clip["id"]}/frames?from={n}&to={n + 1}&format=json')
    served = [v for p in doc['frames'][0]['positions'] for v in p]
    # The page holds float32 positions: equal to the served 6-decimal values within float32
    # rounding (and, for npy ranges, the JSON's 5e-7 of rounding to 6 decimals).
    scale = max(1.0, max(abs(v) for v in served))
    worst = max(abs(a - b) for a, b in zip(drawn, served)) if len(drawn) == len(served) else math.inf
    check(f'scrubbing to frame {n} draws the server\'s positions for frame {n}',
          len(drawn) == len(served) and worst <= 5e-7 + 2 ** -23 * scale,
          f'{len(drawn)} vs {len(served)} values, worst {worst}')
    # Frame steps.
    driver.find_element(By.ID, 'step-forward').click()
    check('a step forward shows the next frame', int(counter.text.split()[1]) == n + 1, counter.text)
    driver.find_element(By.TAG_NAME, 'body').send_keys(Keys.ARROW_LEFT)
    check('the left arrow steps back', int(counter.text.split()[1]) == n, counter.text)
    # The side panel.
    webtest.wait_for(lambda: 'loading' not in driver.find_element(By.ID, 'streams').text, what='streams')
    total = driver.find_element(By.CSS_SELECTOR, '#streams tr.total td.n').text.replace(',', '')
    check('bytes by stream add up to the clip\'s stored bytes', int(total) == clip['stored_bytes'],
          f'{total} vs {clip["stored_bytes"]}')
    webtest.wait_for(lambda: 'loading' not in driver.find_element(By.ID, 'models').text, what='models')
    driver.save_screenshot(os.path.join(artifacts, 'player-scrubbed.png'))


def test_compare(driver, server, a, b, artifacts):
    driver.get(server.url + '/ui/clips/' + urllib.parse.quote(a['name']) + '?with=' +
               urllib.parse.quote(b['name']) + '&mode=ghost')
    webtest.wait_for(lambda: b['name'] in driver.find_element(By.ID, 'compare-message').text,
                     what='the second clip')
    time.sleep(0.4)
    driver.save_screenshot(os.path.join(artifacts, 'player-ghost.png'))
    check('a second clip plays on the same timeline', True)


def similar_entries(driver):
    return driver.find_elements(By.CSS_SELECTOR, '#similar-results li')


def shown_matches(driver):
    """The listed matches as (collection/name, frames text, distance text) and their data-*."""
    return [(e.find_element(By.CSS_SELECTOR, 'a.similar-clip').text, e.find_element(By.CSS_SELECTOR, '.frames').text,
             e.find_element(By.CSS_SELECTOR, '.distance').text, int(e.get_attribute('data-id')),
             int(e.get_attribute('data-from')), int(e.get_attribute('data-to')))
            for e in similar_entries(driver)]


def served_matches(answer):
    return [(f'{m["collection"]}/{m["name"]}', f'frames {m["from"]}–{m["to"] - 1}', f'distance {m["distance"]:.3f}',
             m['id'], m['from'], m['to']) for m in answer['matches']]


def click_find_similar(driver):
    """Clicks Find similar; what the button and the status were right after the click (the
    request is on its way then), and the status once the button is enabled again."""
    during = driver.execute_script(
        "const b = document.getElementById('find-similar'); b.click();"
        " return [b.disabled, document.getElementById('similar-status').textContent];")
    webtest.wait_for(lambda: driver.find_element(By.ID, 'find-similar').is_enabled(), what='the search to end')
    return during, driver.find_element(By.ID, 'similar-status')


def test_similar(driver, server, clip, listed, artifacts):
    names = {f'{c["collection"]}/{c["name"]}' for c in listed}
    driver.get(server.url + '/ui/clips/' + urllib.parse.quote(clip['name']) + '?autoplay=0')
    webtest.wait_for(lambda: driver.execute_script('return window.__mocarc && window.__mocarc.drawnFrame') == 0,
                     what='the player')
    # The whole clip: no loop range, so /search is asked without from and to.
    during, status = click_find_similar(driver)
    check('Find similar is disabled and says so while it searches', during == [True, 'searching…'], f'{during}')
    whole = server.json(f'/search?like={clip["id"]}&top=10')
    shown = shown_matches(driver)
    check('the whole clip\'s matches are the server\'s', shown == served_matches(whole) and len(shown) >= 2,
          f'{shown} vs {served_matches(whole)}')
    check('the matches are clips of the archive', all(m[0] in names for m in shown), f'{shown}')
    check('the whole clip is matched with whole clips', all((m[4], m[5]) == (0, next(c['frames'] for c in listed if c['id'] == m[3]))
                                                             for m in shown), f'{shown}')
    check('the status names the whole clip and the clip left out',
          'the whole clip' in status.text and '1 left out' in status.text and
          'synthetic/sinusoidal: no body roles' in status.find_element(By.CSS_SELECTOR, '.left-out').get_attribute('title'),
          status.text)
    # A loop range set with the keys: from 1 s to 2 s (shift-arrows step a second).
    body = driver.find_element(By.TAG_NAME, 'body')
    fps = round(clip['fps'])
    for key in [Keys.HOME, Keys.SHIFT + Keys.ARROW_RIGHT, '[', Keys.SHIFT + Keys.ARROW_RIGHT, ']']:
        body.send_keys(key)
    first, end = fps, 2 * fps + 1
    check('the keys set the loop range', driver.find_element(By.ID, 'loop-range').text == f'{first}–{end - 1}',
          driver.find_element(By.ID, 'loop-range').text)
    during, status = click_find_similar(driver)
    webtest.wait_for(lambda: f'frames {first}–{end - 1}' in status.text, what='the range\'s matches')
    ranged = server.json(f'/search?like={clip["id"]}&from={first}&to={end}&top=10')
    shown = shown_matches(driver)
    check('the range\'s matches are the server\'s', shown == served_matches(ranged) and shown != served_matches(whole),
          f'{shown} vs {served_matches(ranged)}')
    check('the range\'s matches are clips of the archive', shown and all(m[0] in names for m in shown), f'{shown}')
    driver.execute_script("document.getElementById('similar-results').scrollIntoView({ block: 'end' })")
    driver.save_screenshot(os.path.join(artifacts, 'player-similar.png'))
    # Compare with the first match: its first matched frame plays with the range's first frame.
    top = shown[0]
    similar_entries(driver)[0].find_element(By.CSS_SELECTOR, 'button.similar-compare').click()
    webtest.wait_for(lambda: top[0].split('/', 1)[1] in driver.find_element(By.ID, 'compare-message').text,
                     what='the match beside the clip')
    check('the comparison is in the URL', f'align={first}%3A{top[4]}' in driver.current_url or
          f'align={first}:{top[4]}' in driver.current_url, driver.current_url)
    driver.find_element(By.CSS_SELECTOR, '.transport button').click()  # |◀: the loop's first frame
    webtest.wait_for(lambda: driver.execute_script('return window.__mocarc.withDrawnFrame') == top[4],
                     what=f'the match\'s frame {top[4]} with frame {first}')
    check('the match\'s range plays with the clip\'s range', True)
    driver.save_screenshot(os.path.join(artifacts, 'player-similar-compare.png'))
    # The first entry opens its clip, looping over the matched range.
    similar_entries(driver)[0].find_element(By.CSS_SELECTOR, 'a.similar-clip').click()
    title = top[0].split('/', 1)[1]
    webtest.wait_for(lambda: driver.find_element(By.ID, 'clip-title').text == title, what=f'the player of {title}')
    loop_text = webtest.wait_for(lambda: driver.find_element(By.ID, 'loop-range').text, what='the loop range')
    check('the first match opens its clip', driver.find_element(By.ID, 'clip-title').text == title != clip['name'])
    check('the opened clip loops over the matched range', loop_text == f'{top[4]}–{top[5] - 1}' and
          driver.find_element(By.ID, 'loop').is_selected(), f'{loop_text} vs {top[4]}–{top[5] - 1}')
    frame = driver.execute_script('return window.__mocarc.frame')
    check('the opened clip plays in the matched range', top[4] <= frame < top[5], f'frame {frame}')


def test_similar_error(driver, server, clip, artifacts):
    driver.get(server.url + '/ui/clips/' + urllib.parse.quote(clip['name']) + '?autoplay=0')
    webtest.wait_for(lambda: driver.execute_script('return window.__mocarc && window.__mocarc.drawnFrame') == 0,
                     what='the player')
    _, status = click_find_similar(driver)
    check('a clip without body roles shows the server\'s reason',
          'no body roles' in status.text and 'error' in status.get_attribute('class') and not similar_entries(driver),
          status.text)
    driver.save_screenshot(os.path.join(artifacts, 'player-similar-error.png'))
    # The console logs the 400 of the search; nothing else.
    return [e for e in driver.get_log('browser') if e.get('level') == 'SEVERE' and '/search?' not in e.get('message', '')]


def values(driver, selector):
    return {e.get_attribute('data-key'): e.get_attribute('data-value')
            for e in driver.find_elements(By.CSS_SELECTOR, selector)}


def test_report(driver, server, report, artifacts):
    driver.get(server.url + '/ui/report')
    webtest.wait_for(lambda: driver.find_elements(By.ID, 'by-stream'), what='the report')
    totals = values(driver, '#totals .figure')
    for key in ['clips', 'frames', 'raw_f32_bytes', 'stored_bytes', 'db_file_bytes']:
        check(f'report {key} equals report --json', int(totals[key]) == report[key], f'{totals[key]} vs {report[key]}')
    for key in ['ratio', 'duration_s', 'bytes_per_second']:
        check(f'report {key} equals report --json', math.isclose(float(totals[key]), report[key], rel_tol=1e-12),
              f'{totals[key]} vs {report[key]}')
    page_streams = {r.get_attribute('data-key'): int(r.find_element(By.CSS_SELECTOR, 'td[data-key="bytes"]').get_attribute('data-value'))
                    for r in driver.find_elements(By.CSS_SELECTOR, '#by-stream tr')}
    check('bytes by stream equal report --json', page_streams == {k: v['bytes'] for k, v in report['by_stream'].items()},
          f'{page_streams} vs {report["by_stream"]}')
    page_collections = {}
    for r in driver.find_elements(By.CSS_SELECTOR, '#by-collection tbody tr'):
        page_collections[r.get_attribute('data-key')] = {
            k: int(r.find_element(By.CSS_SELECTOR, f'td[data-key="{k}"]').get_attribute('data-value'))
            for k in ['clips', 'frames', 'raw_f32_bytes', 'stored_bytes']}
    expected = {c['collection']: {k: c[k] for k in ['clips', 'frames', 'raw_f32_bytes', 'stored_bytes']}
                for c in report['by_collection']}
    check('bytes by collection equal report --json', page_collections == expected, f'{page_collections} vs {expected}')
    use = {r.get_attribute('data-key'): r for r in driver.find_elements(By.CSS_SELECTOR, '#errors tbody tr')}
    tolerance = report['errors']['tolerance_use']
    shown = {k: float(use['tolerance_use'].find_element(By.CSS_SELECTOR, f'td[data-key="{k}"]').get_attribute('data-value'))
             for k in ['count', 'min', 'median', 'p90', 'max']}
    check('target use equals report --json', all(math.isclose(shown[k], tolerance[k], rel_tol=1e-12, abs_tol=0) for k in shown),
          f'{shown} vs {tolerance}')
    top = [r.get_attribute('data-id') for r in driver.find_elements(By.CSS_SELECTOR, '#top-clips tbody tr')]
    check('the largest clips are report --json\'s', top == [str(c['id']) for c in report['top_clips']])
    bins = driver.execute_script(
        "return [...document.querySelectorAll('svg.histogram')[1].querySelectorAll('g.bin title')].map(t => t.textContent)")
    counted = sum(int(t.split(': ')[1].split()[0]) for t in bins)
    check('the target-use histogram counts every clip with a tolerance', counted == tolerance['count'],
          f'{counted} vs {tolerance["count"]}')
    driver.save_screenshot(os.path.join(artifacts, 'report.png'))


def test_bad_clip(driver, server, artifacts):
    driver.get(server.url + '/ui/clips/no-such-clip')
    error = webtest.wait_for(lambda: driver.find_element(By.ID, 'error'), what='the error message')
    text = error.text
    check('a bad clip name shows a clear message', 'not found' in text and 'no-such-clip' in text, text)
    driver.save_screenshot(os.path.join(artifacts, 'bad-clip.png'))
    # The console logs the 404 of the clip's record; nothing else.
    return [e for e in driver.get_log('browser') if e.get('level') == 'SEVERE' and 'no-such-clip' not in e.get('message', '')]


def test_serving(server):
    import urllib.request
    with urllib.request.urlopen(server.url + '/ui/', timeout=10) as r:
        csp = r.headers.get('Content-Security-Policy', '')
        html = r.read().decode()
        check('the shell is HTML', r.headers.get('Content-Type', '').startswith('text/html'))
        check('the CSP allows only the own origin', "default-src 'self'" in csp and 'http' not in csp, csp)
    asset = html.split('src="')[1].split('"')[0]
    with urllib.request.urlopen(server.url + asset, timeout=10) as r:
        check('scripts are text/javascript', r.headers.get('Content-Type', '').startswith('text/javascript'))
        check('hashed assets are immutable', 'immutable' in r.headers.get('Cache-Control', ''))
        etag = r.headers.get('ETag')
    request = urllib.request.Request(server.url + asset, headers={'If-None-Match': etag})
    try:
        urllib.request.urlopen(request, timeout=10)
        check('an asset\'s ETag answers 304', False, 'got 200')
    except urllib.error.HTTPError as e:
        check('an asset\'s ETag answers 304', e.code == 304, str(e.code))
    check('no CDN or other origin in the page', 'http' not in html, html)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--mocarc', required=True)
    parser.add_argument('--data', required=True)
    parser.add_argument('--artifacts', required=True)
    args = parser.parse_args()
    os.makedirs(args.artifacts, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix='mocarc-web-') as tmp:
        db = os.path.join(tmp, 'web.db')
        webtest.run(args.mocarc, 'ingest', '--db', db, '--collection', 'tests', '--units', 'cm',
                    '--tolerance', '1cm', *[os.path.join(args.data, c) for c in CLIPS])
        webtest.run(args.mocarc, 'ingest', '--db', db, '--collection', 'synthetic', '--units', 'cm',
                    '--tolerance', '1cm', os.path.join(args.data, NO_ROLES))
        listed = json.loads(webtest.run(args.mocarc, 'ls', '--db', db, '--json'))
        report = json.loads(webtest.run(args.mocarc, 'report', '--db', db, '--json'))
        server = webtest.Server(args.mocarc, db)
        driver = webtest.browser()
        try:
            test_serving(server)
            test_catalogue(driver, server, listed, args.artifacts)
            longest = max(listed, key=lambda c: c['frames'])
            test_player(driver, server, longest, args.artifacts)
            others = [c for c in listed if c['id'] != longest['id'] and c['collection'] == 'tests']
            test_compare(driver, server, others[0], others[1], args.artifacts)
            test_similar(driver, server, longest, listed, args.artifacts)
            test_report(driver, server, report, args.artifacts)
            errors = webtest.console_errors(driver)
            check('the console has no error', not errors, json.dumps(errors))
            stray = test_bad_clip(driver, server, args.artifacts)
            check('the console has no other error on the bad page', not stray, json.dumps(stray))
            no_roles = next(c for c in listed if c['collection'] == 'synthetic')
            stray = test_similar_error(driver, server, no_roles, args.artifacts)
            check('the console has no other error on the refused search', not stray, json.dumps(stray))
        finally:
            webtest.close(driver)
            server.stop()
    print(f'{len(passed)} passed, {len(failures)} failed')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
