"""The README's generated blocks: the text between `<!-- generated:NAME -->` and
`<!-- /generated:NAME -->` is the report's; everything else in the file is left as it is."""

import re


def replace_block(text, name, body):
    """`text` with the block `name` holding `body`; unchanged where its markers are absent."""
    pattern = re.compile(
        r"(<!-- generated:" + re.escape(name) + r" -->)(.*?)(<!-- /generated:" + re.escape(name) + r" -->)", re.S
    )
    match = pattern.search(text)
    if match is None:
        return text
    return text[: match.start(2)] + "\n" + body.strip("\n") + "\n" + text[match.end(2) :]


def rewrite(path, blocks):
    """Rewrites the named blocks of the file at `path` ({name: body}); returns whether it changed.
    A missing file, or one without the markers, is left alone."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except FileNotFoundError:
        return False
    new = text
    for name, body in blocks.items():
        new = replace_block(new, name, body)
    if new == text:
        return False
    with open(path, "w", encoding="utf-8") as f:
        f.write(new)
    return True
