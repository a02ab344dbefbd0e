#!/usr/bin/env bash
# check-listings.sh — keeps the book's promise that every listing is compiled.
#
# The book never contains hand-typed Rust. Every Rust listing is pulled in by
# mdBook from a file of the workspace with `{{#include PATH}}` (or a line range
# `PATH:N`, `PATH:A:B`, `PATH::B`, `PATH:A:`, or an anchor `PATH:name`), and
# those files are compiled by the workspace's own `cargo build` / `cargo test`.
# This script checks the half of that promise the compiler cannot see:
#
#   1. every `{{#include ...}}` (also `#rustdoc_include`, `#playground`) in
#      book/src/**/*.md names an existing file, its line range lies inside the
#      file and is not empty, and its anchor (if any) exists;
#   2. every ```rust code block (any fence whose info string marks it as Rust,
#      including bare rustdoc attributes such as ```ignore) consists of include
#      lines only — no hand-written Rust; and no code block is left untagged
#      (mdBook and rustdoc treat an untagged block as Rust);
#   3. a line `<!-- expect: TEXT -->` placed before a code block pins it: the
#      block's included text must contain TEXT (fixed string). This catches a
#      line range that has drifted because the source file changed;
#   4. every chapter that SUMMARY.md links to exists.
#
# Plain ```text, ```toml, ```console, ... blocks may hold anything.
# Not detected: indented (four-space) code blocks; the book uses fences only.
#
# Usage: book/check-listings.sh [BOOK_DIR]   (default: the directory of this
# script). Runs from any working directory; needs bash, coreutils, grep, sed,
# awk. Exits 0 when all is well, 1 with one message per problem otherwise.

set -euo pipefail

book_dir="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)}"
book_dir="$(cd "$book_dir" && pwd)"
src_dir="$book_dir/src"

if [[ ! -d "$src_dir" ]]; then
    echo "check-listings: no source directory $src_dir" >&2
    exit 1
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

errors=0
fail() {
    echo "check-listings: $*" >&2
    errors=$((errors + 1))
}

# Lines of a file, counting a last line without a trailing newline.
count_lines() { awk 'END { print NR }' "$1"; }

# Parses one Markdown file and prints tab-separated records:
#   INC  line  block  spec     an include directive (block 0: outside code)
#   EXP  line  block  text     an expectation attached to a code block
#   BAD  line  message         a violation found while parsing
parse_markdown() {
    awk '
    function trim(s) { sub(/^[ \t]+/, "", s); sub(/[ \t]+$/, "", s); return s }
    # Does a fence info string mark a Rust block (for mdBook / rustdoc)?
    function is_rust(info,    n, t, i) {
        n = split(info, t, /[ ,\t]+/)
        for (i = 1; i <= n; i++) {
            if (t[i] == "rust" || t[i] == "rs" || t[i] == "ignore" || t[i] == "no_run" ||
                t[i] == "should_panic" || t[i] == "compile_fail" || t[i] == "noplayground" ||
                t[i] == "editable" || t[i] ~ /^edition[0-9]+$/)
                return 1
        }
        return 0
    }
    # Prints every unescaped include directive on the line.
    function scan_includes(s, block,    pre, d, spec) {
        while (match(s, /[{][{][ \t]*#(include|rustdoc_include|playground)[ \t]+[^}]*[}][}]/)) {
            pre = (RSTART > 1) ? substr(s, RSTART - 1, 1) : ""
            d = substr(s, RSTART, RLENGTH)
            s = substr(s, RSTART + RLENGTH)
            if (pre == "\\") continue
            spec = d
            sub(/^[{][{][ \t]*#[a-z_]+[ \t]+/, "", spec)
            sub(/[ \t]*[}][}]$/, "", spec)
            print "INC\t" FNR "\t" block "\t" spec
        }
    }
    # Length of the fence opening the line (3+ backticks or tildes after at
    # most three spaces), or 0. Sets fence_char.
    function fence_len(s,    c, n) {
        if (s ~ /^    /) return 0
        sub(/^ +/, "", s)
        c = substr(s, 1, 1)
        if (c != "`" && c != "~") return 0
        n = 0
        while (substr(s, n + 1, 1) == c) n++
        if (n < 3) return 0
        fence_char = c
        return n
    }
    BEGIN { in_fence = 0; block = 0; np = 0 }
    {
        line = $0
        if (!in_fence) {
            n = fence_len(line)
            if (n > 0) {
                info = line
                sub(/^ +/, "", info)
                info = trim(substr(info, n + 1))
                if (!(fence_char == "`" && index(info, "`"))) {
                    in_fence = 1; open_char = fence_char; open_len = n
                    block++; rust = is_rust(info); incs = 0; bad = 0; start = FNR
                    if (info == "")
                        print "BAD\t" FNR "\tuntagged code block (mdBook treats it as Rust): tag it ```text, ```console, ... or make it a ```rust include"
                    for (i = 1; i <= np; i++) print "EXP\t" pend_line[i] "\t" block "\t" pend[i]
                    np = 0
                    next
                }
            }
            if (line ~ /^[ \t]*<!--[ \t]*expect:/) {
                t = line
                sub(/^[ \t]*<!--[ \t]*expect:[ \t]*/, "", t)
                sub(/[ \t]*-->[ \t]*$/, "", t)
                np++; pend[np] = t; pend_line[np] = FNR
                next
            }
            scan_includes(line, 0)
            next
        }
        # Inside a fence: does this line close it?
        c = line
        sub(/^ ? ? ?/, "", c)
        k = 0
        while (substr(c, k + 1, 1) == open_char) k++
        if (k >= open_len && trim(substr(c, k + 1)) == "") {
            if (rust && incs == 0 && !bad)
                print "BAD\t" start "\t```rust block without an include: Rust listings must be {{#include}}d from compiled source"
            in_fence = 0
            next
        }
        whole = (line ~ /^[ \t]*[{][{][ \t]*#(include|rustdoc_include|playground)[ \t]+[^}]*[}][}][ \t]*$/)
        if (whole) incs++
        scan_includes(line, block)
        if (rust && !whole && trim(line) != "" && !bad) {
            print "BAD\t" FNR "\thand-written Rust in a ```rust block (opened at line " start "): " trim(line)
            bad = 1
        }
    }
    END {
        if (in_fence) print "BAD\t" start "\tcode block never closed"
        for (i = 1; i <= np; i++) print "BAD\t" pend_line[i] "\texpect marker not followed by a code block"
    }
    ' "$1"
}

# Checks one include spec relative to the Markdown file's directory; appends
# the included text to $2 (the block's content file). Messages name $3.
check_include() {
    local spec="$1" out="$2" where="$3" dir="$4"
    local path rest a b n
    path="${spec%%:*}"
    rest=""
    [[ "$spec" == *:* ]] && rest="${spec#*:}"
    local file="$dir/$path"
    if [[ ! -e "$file" ]]; then
        fail "$where: included file does not exist: $path (resolved to $file)"
        return
    fi
    if [[ ! -f "$file" || ! -r "$file" ]]; then
        fail "$where: included path is not a readable file: $path"
        return
    fi
    n="$(count_lines "$file")"
    if [[ -z "$rest" ]]; then
        cat "$file" >>"$out"
        [[ "$n" -gt 0 ]] || fail "$where: included file is empty: $path"
        return
    fi
    if [[ "$rest" =~ ^[0-9]*(:[0-9]*)?$ ]]; then
        if [[ "$rest" == *:* ]]; then
            a="${rest%%:*}"
            b="${rest#*:}"
        else
            a="$rest"
            b="$rest"
        fi
        [[ -n "$a" ]] || a=1
        [[ -n "$b" ]] || b="$n"
        a=$((10#$a))
        b=$((10#$b))
        if ((a < 1)); then
            fail "$where: line numbers start at 1: $spec"
        elif ((a > b)); then
            fail "$where: empty line range $a..$b: $spec"
        elif ((b > n)); then
            fail "$where: line range $a..$b is out of bounds ($path has $n lines): $spec"
        else
            sed -n "${a},${b}p" "$file" >>"$out"
            if ! sed -n "${a},${b}p" "$file" | grep -q '[^[:space:]]'; then
                fail "$where: line range $a..$b of $path is blank: $spec"
            fi
        fi
        return
    fi
    # An anchor: `// ANCHOR: name` ... `// ANCHOR_END: name`.
    local name="$rest"
    if ! grep -Eq "ANCHOR:[[:space:]]*${name}([^[:alnum:]_]|$)" "$file"; then
        fail "$where: anchor '$name' not found in $path"
        return
    fi
    if ! grep -Eq "ANCHOR_END:[[:space:]]*${name}([^[:alnum:]_]|$)" "$file"; then
        fail "$where: anchor '$name' has no ANCHOR_END in $path"
        return
    fi
    awk -v name="$name" '
        $0 ~ ("ANCHOR_END:[ \t]*" name "([^A-Za-z0-9_]|$)") { on = 0; next }
        $0 ~ ("ANCHOR:[ \t]*" name "([^A-Za-z0-9_]|$)") { on = 1; next }
        on && $0 !~ /ANCHOR(_END)?:/ { print }
    ' "$file" >>"$out"
}

mapfile -t md_files < <(find "$src_dir" -type f -name '*.md' | LC_ALL=C sort)
if [[ ${#md_files[@]} -eq 0 ]]; then
    echo "check-listings: no Markdown files under $src_dir" >&2
    exit 1
fi

n_includes=0
n_rust_blocks=0
n_expect=0
for md in "${md_files[@]}"; do
    rel="${md#"$book_dir"/}"
    dir="$(dirname "$md")"
    records="$tmp/records"
    parse_markdown "$md" >"$records"
    rm -f "$tmp"/block.* "$tmp"/broken.*
    declare -A seen_block=()
    while IFS=$'\t' read -r kind line a b; do
        case "$kind" in
        INC)
            n_includes=$((n_includes + 1))
            # a = block, b = spec
            out="$tmp/block.$a"
            touch "$out"
            [[ "$a" == 0 ]] || seen_block[$a]=1
            before=$errors
            check_include "$b" "$out" "$rel:$line" "$dir"
            # A block whose include failed has already been reported; do not
            # also report its pins.
            ((errors == before)) || touch "$tmp/broken.$a"
            ;;
        BAD)
            fail "$rel:$line: $a"
            ;;
        esac
    done <"$records"
    # Expectations need the blocks' content, so check them after all includes.
    while IFS=$'\t' read -r kind line a b; do
        [[ "$kind" == EXP ]] || continue
        n_expect=$((n_expect + 1))
        out="$tmp/block.$a"
        [[ -e "$tmp/broken.$a" ]] && continue
        if [[ ! -f "$out" ]]; then
            fail "$rel:$line: expect marker precedes a code block with no include"
        elif ! grep -qF -- "$b" "$out"; then
            fail "$rel:$line: the listing after this marker no longer contains \"$b\" (the included lines have drifted?)"
        fi
    done <"$records"
    n_rust_blocks=$((n_rust_blocks + ${#seen_block[@]}))
    unset seen_block
done

# Chapters linked from SUMMARY.md must exist (draft chapters have empty links).
summary="$src_dir/SUMMARY.md"
if [[ ! -f "$summary" ]]; then
    fail "src/SUMMARY.md is missing"
else
    while IFS= read -r link; do
        [[ -z "$link" ]] && continue
        [[ -f "$src_dir/$link" ]] || fail "src/SUMMARY.md links to a missing chapter: $link"
    done < <(grep -o '\]([^)]*)' "$summary" | sed 's/^](//; s/)$//; s/#.*$//')
fi

if ((errors > 0)); then
    echo "check-listings: FAILED with $errors problem(s)" >&2
    exit 1
fi
echo "check-listings: OK — ${#md_files[@]} chapter file(s), $n_includes include(s) in $n_rust_blocks code block(s), $n_expect pinned listing(s), no hand-written Rust"
