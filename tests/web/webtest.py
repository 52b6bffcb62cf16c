"""What the browser test and the viewer benchmark share: a small archive, `mocarc serve` on an
ephemeral loopback port, and Debian's chromium driven headless by Debian's chromedriver.

Run by /usr/bin/python3 (Debian's, which has python3-selenium); see docs/web.md.
"""
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

CHROMIUM = '/usr/bin/chromium'
CHROMEDRIVER = '/usr/bin/chromedriver'


class Server:
    """`mocarc serve --port 0` over DB; .url is read from its address line."""

    def __init__(self, mocarc, db, *extra):
        self.process = subprocess.Popen([mocarc, 'serve', '--db', db, '--port', '0', *extra],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        found = re.search(r'on (http://\S+)', line)
        if not found:
            self.process.kill()
            raise RuntimeError(f'mocarc serve did not start: {line!r} {self.process.stderr.read()}')
        self.url = found.group(1)

    def get(self, path):
        with urllib.request.urlopen(self.url + path, timeout=30) as response:
            return response.read()

    def json(self, path):
        return json.loads(self.get(path))

    def stop(self):
        self.process.terminate()
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()


def run(mocarc, *args):
    done = subprocess.run([mocarc, *args], capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f'mocarc {" ".join(args)}: exit {done.returncode}: {done.stderr}')
    return done.stdout


def browser(width=1400, height=900):
    """Headless chromium with software WebGL and a profile of its own, its console logged."""
    profile = tempfile.mkdtemp(prefix='mocarc-chromium-')
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ['--headless=new', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
                 '--disable-component-update', '--disable-sync', '--no-first-run',
                 '--disable-default-apps', '--disable-extensions', '--use-angle=swiftshader',
                 '--enable-unsafe-swiftshader', '--disable-dev-shm-usage', f'--user-data-dir={profile}',
                 f'--window-size={width},{height}']:
        options.add_argument(flag)
    options.set_capability('goog:loggingPrefs', {'browser': 'ALL'})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(30)
    driver.mocarc_profile = profile
    return driver


def close(driver):
    try:
        driver.quit()
    finally:
        shutil.rmtree(driver.mocarc_profile, ignore_errors=True)


def wait_for(condition, timeout=15.0, what='a condition'):
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        try:
            last = condition()
            if last:
                return last
        except Exception as e:  # the page is not there yet
            last = e
        time.sleep(0.05)
    raise AssertionError(f'timed out after {timeout} s waiting for {what} (last: {last!r})')


def console_errors(driver):
    return [e for e in driver.get_log('browser') if e.get('level') == 'SEVERE']
