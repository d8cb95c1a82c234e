"""The HTML report: self-contained (no network fetch), and checked in a real headless browser."""

import html
import json
import shutil

import pytest

from losca.cli import main
from losca.provenance import platform_line, platform_record

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
DRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def folders(tmp_path_factory, short_reproduction):
    root = tmp_path_factory.mktemp("reports")
    commands = {
        "campaign": ["campaign", "straight-line-v1", "--n", "400", "--seed", "3", "--out", root / "campaign", "--no-figures"],
        "compare": ["compare", "straight-line-v1", "--laws", "paper,biased,mvp", "--n", "300", "--out", root / "compare", "--no-figures"],
    }
    for args in commands.values():
        assert main([str(a) for a in args]) == 0
    found = {"reproduce": short_reproduction[0], **{name: root / name for name in commands}}
    for folder in found.values():
        assert main(["report", str(folder)]) == 0
    return found


def test_reports_are_self_contained(folders):
    for name in ("reproduce", "campaign", "compare"):
        page = (folders[name] / "report.html").read_text()
        after_library = page.split("</script>", 1)[1]
        assert "<script src=" not in page and 'href="http' not in after_library and "cdn.plot.ly" not in after_library
        assert "Run and versions" in page and "losca" in page


def test_each_report_names_the_platform_its_run_was_flown_on(folders):
    """The run's platform as its output recorded it (a campaign's per shard), apart from the report's own versions."""
    line = html.escape(platform_line(platform_record()))
    for name in ("reproduce", "campaign", "compare"):
        page = (folders[name] / "report.html").read_text()
        assert line in page and "python (this report)" in page, name
    assert "<h2>Flown on</h2>" in (folders["campaign"] / "report.html").read_text()
    assert f"Flown on: {platform_line(platform_record())}." in (folders["compare"] / "compare.md").read_text()


@pytest.mark.parametrize(
    ("name", "file", "damage", "says"),
    [
        ("campaign", "summary.json", lambda d: d.pop("risk_ratio"), "field 'risk_ratio' missing"),
        ("campaign", "summary.json", lambda d: d.update(flown_on=[{"shards": 1}]), "field 'encounters' missing"),
        ("compare", "compare.json", lambda d: d.update(laws=[1, 2]), "AttributeError"),
        ("reproduce", "summary.json", lambda d: d.update(cases=None), "TypeError"),
    ],
)
def test_a_damaged_output_is_one_line_and_writes_nothing(tmp_path, capsys, folders, name, file, damage, says):
    folder = tmp_path / name
    shutil.copytree(folders[name], folder)
    (folder / "report.html").unlink()
    data = json.loads((folder / file).read_text())
    damage(data)
    (folder / file).write_text(json.dumps(data))
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"holds a {name} output that losca report cannot read ({says}" in err[0], err
    assert not (folder / "report.html").exists()


def test_report_refuses_a_folder_it_cannot_read(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "holds no output of losca reproduce, campaign or compare" in capsys.readouterr().err
    (tmp_path / "summary.json").write_text("{}")  # a `losca run` folder: its summary.json alone is no report's
    assert main(["report", str(tmp_path)]) == 2
    assert "(summary.json with claims.md, campaign.json with summary.json, or compare.json)" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing")]) == 2


@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None or DRIVER is None, reason="no Chromium/chromedriver installed (apt-get install chromium chromium-driver)")
def test_reports_render_in_a_real_browser(folders):
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install selenium)")
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--host-resolver-rules=MAP * ~NOTFOUND"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    try:
        campaign = json.loads((folders["campaign"] / "summary.json").read_text())
        compare = json.loads((folders["compare"] / "compare.json").read_text())
        expected = {
            "reproduce": ["Claims table", "paper-scenario-1-v1"],
            "campaign": [f"{campaign['risk_ratio']:.4g}", "straight-line-v1"],
            "compare": [f"{compare['laws']['biased']['risk_ratio']:.4g}", "mvp"],
        }
        for name, numbers in expected.items():
            driver.get((folders[name] / "report.html").as_uri())
            plots = driver.find_elements(By.CSS_SELECTOR, "div.plot > div")
            assert plots, name
            rendered = driver.execute_script("return Array.from(document.querySelectorAll('.js-plotly-plot')).map(p => p.querySelectorAll('.main-svg').length)")
            assert len(rendered) == len(plots) and all(n > 0 for n in rendered), (name, rendered)
            text = driver.find_element(By.TAG_NAME, "body").text
            for number in numbers:
                assert number in text, (name, number)
            errors = [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]
            assert not errors, (name, errors)
    finally:
        driver.quit()
