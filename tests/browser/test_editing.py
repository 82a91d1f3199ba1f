"""Editing on the sample page: the token dialog, the metadata form, delete with confirmation, upload."""

from __future__ import annotations

from selvedge.synth import default_lights, synthesize

from ..server.zips import zip_capture


def _set_token(page, token: str) -> None:
    page.locator(".token-button").click()
    page.locator('.token-dialog input[name="token"]').fill(token)
    page.locator(".token-save").click()
    page.wait_for_selector('.token-control[data-signed-in="true"]')


def _api_error(site, method: str, path: str, token: str, **kwargs) -> str:
    response = site.client.request(method, path, headers={"Authorization": f"Bearer {token}"}, **kwargs)
    assert response.status_code >= 400, response.text
    return response.json()["error"]["message"]


def test_edit_with_a_token(viewer, site, console):
    console.allow(r"status of 400")  # Chromium logs the refused PATCH (the invalid weight) as a console error
    sample_id = site.ids["dome"]
    original = site.client.get(f"/api/samples/{sample_id}").json()["data"]["name"]
    page = viewer.open("dome").page
    assert page.locator(".edit-form").count() == 0
    _set_token(page, site.token)
    form = page.locator(".edit-form")
    form.wait_for()
    try:
        form.locator('input[name="name"]').fill("Renamed dome")
        form.locator(".edit-save").click()
        page.wait_for_function("() => document.querySelector('.edit-status').textContent === 'Saved.'")
        assert site.client.get(f"/api/samples/{sample_id}").json()["data"]["name"] == "Renamed dome"
        assert page.locator(".sample-info h1").inner_text() == "Renamed dome"
        assert page.locator('.sample-metadata [data-field="name"]').inner_text() == "Renamed dome"

        # An invalid weight: the API's own message, next to the form.
        expected = _api_error(site, "PATCH", f"/api/samples/{sample_id}", site.token, json={"weight_gsm": 99999})
        form.locator('input[name="weight_gsm"]').fill("99999")
        form.locator(".edit-save").click()
        error = page.locator(".edit-error")
        error.wait_for()
        assert error.inner_text() == expected

        form.locator('input[name="weight_gsm"]').fill("")
        form.locator('input[name="name"]').fill(original)
        form.locator(".edit-save").click()
        page.wait_for_function("() => document.querySelector('.edit-status').textContent === 'Saved.'")
        assert site.client.get(f"/api/samples/{sample_id}").json()["data"]["name"] == original
    finally:
        site.client.patch(f"/api/samples/{sample_id}", json={"name": original},
                          headers={"Authorization": f"Bearer {site.token}"})


def test_without_a_token_no_controls_and_a_wrong_token_is_refused(viewer, site, console):
    page = viewer.open("twill").page
    assert page.locator(".edit-form").count() == 0
    assert page.locator(".delete-button").count() == 0
    assert page.locator(".upload-button").is_hidden()

    console.allow(r"status of 40[13]")  # Chromium logs the refused request as a console error
    wrong = "slv_not-a-real-token"
    expected = _api_error(site, "PATCH", f"/api/samples/{site.ids['twill']}", wrong, json={"name": "Nope"})
    _set_token(page, wrong)
    form = page.locator(".edit-form")
    form.locator('input[name="name"]').fill("Nope")
    form.locator(".edit-save").click()
    error = page.locator(".edit-error")
    error.wait_for()
    assert error.inner_text() == expected
    assert error.get_attribute("data-status") == "401"
    assert site.client.get(f"/api/samples/{site.ids['twill']}").json()["data"]["name"] == "Indigo twill"

    page.locator(".token-sign-out").click()
    page.wait_for_selector('.token-control[data-signed-in="false"]')
    assert page.locator(".edit-form").count() == 0


def test_upload_a_capture_then_delete_it(viewer, site, tmp_path):
    folder = synthesize(tmp_path / "capture", kind="rib", size=(64, 64), pixel_size_mm=0.5, colours=["7a4b3c"],
                        seed=11, lights=default_lights(6, slant=45.0))
    archive = zip_capture(folder, tmp_path / "capture.zip")
    page = viewer.open("dome").page
    _set_token(page, site.token)
    page.locator(".upload-button").click()
    dialog = page.locator(".upload-dialog")
    dialog.locator('input[name="file"]').set_input_files(str(archive))
    dialog.locator('input[name="name"]').fill("Uploaded rib")
    dialog.locator(".upload-submit").click()
    link = dialog.locator(".new-sample-link")
    link.wait_for()
    assert dialog.get_attribute("data-progress-seen") == "true"
    assert dialog.locator(".upload-progress").evaluate("p => p.value") == 1
    href = link.get_attribute("href")
    new_id = href.rsplit("/", 1)[1]
    assert site.client.get(f"/api/samples/{new_id}").json()["data"]["name"] == "Uploaded rib"

    try:
        link.click()
        page.wait_for_url(f"**{href}")
        viewer.wait_ready()
        page.locator(".delete-button").click()
        confirm = page.locator(".delete-confirm-button")
        confirm.wait_for()
        assert site.client.get(f"/api/samples/{new_id}").status_code == 200  # not before confirming
        confirm.click()
        page.wait_for_url(f"{site.url}/")
        assert site.client.get(f"/api/samples/{new_id}").status_code == 404
    finally:
        site.client.delete(f"/api/samples/{new_id}", headers={"Authorization": f"Bearer {site.token}"})
