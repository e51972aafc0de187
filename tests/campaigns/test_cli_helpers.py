"""campaigns.cli's shared helpers: one-line errors naming the file."""

import pytest

from campaigns.cli import UsageError, read_json


def test_read_json_reads_a_document(tmp_path):
    path = tmp_path / "a.json"
    path.write_text('{"iid": [1, 2]}')
    assert read_json(path) == {"iid": [1, 2]}


@pytest.mark.parametrize("text, words", [(None, "cannot read"), ("{not json", "not JSON")])
def test_read_json_errors_are_one_line_naming_the_file(tmp_path, text, words):
    path = tmp_path / "b.json"
    if text is not None:
        path.write_text(text)
    with pytest.raises(UsageError) as err:
        read_json(path)
    message = str(err.value)
    assert message.startswith(f"{path}: {words}") and "\n" not in message
