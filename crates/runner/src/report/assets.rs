//! What the page carries besides its content: the style sheet and the few lines of
//! script that sort a table.

/// The style sheet: readable on a laptop, printable on A4.
pub const STYLE: &str = r#"
:root { --ink: #1d2430; --muted: #5b6472; --rule: #d8dce3; --band: #f4f6f9; --good: #1e7d32; --warn: #b25e00; --bad: #b3261e; }
* { box-sizing: border-box; }
body { font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; color: var(--ink); margin: 0; background: #fff; }
main { max-width: 1240px; margin: 0 auto; padding: 24px 20px 60px; }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 20px; margin: 36px 0 10px; padding-bottom: 4px; border-bottom: 2px solid var(--rule); }
h3 { font-size: 16px; margin: 22px 0 8px; }
p { margin: 6px 0 10px; max-width: 80ch; }
.meta, .note, figcaption { color: var(--muted); font-size: 13px; }
nav { margin: 14px 0 0; font-size: 14px; }
nav a { margin-right: 14px; color: #24588f; text-decoration: none; }
.findings { background: var(--band); border-left: 4px solid #24588f; padding: 10px 16px; margin: 18px 0; }
.findings li { margin: 4px 0; }
.table-wrap { overflow-x: auto; margin: 8px 0 14px; }
table { border-collapse: collapse; font-size: 12.5px; font-variant-numeric: tabular-nums; }
th, td { padding: 3px 4px; border-bottom: 1px solid var(--rule); text-align: right; white-space: nowrap; }
th { background: var(--band); font-weight: 600; vertical-align: bottom; white-space: normal; min-width: 3.2em; }
th.sort { cursor: pointer; }
th.sort::after { content: " ⇅"; color: var(--muted); font-weight: 400; font-size: 10px; }
td.text, th.text { text-align: left; white-space: normal; }
td.verdict { white-space: nowrap; }
tr.baseline td { background: #fff8e1; font-style: italic; }
tr.bounds th { font-weight: 400; color: var(--muted); font-size: 12px; }
td.binds { background: #fff1d6; font-weight: 600; }
td.violates { background: #fde2df; color: var(--bad); font-weight: 600; }
.below_action { color: var(--good); font-weight: 600; }
.between_action_and_limit { color: var(--warn); font-weight: 600; }
.above_limit { color: var(--bad); font-weight: 600; }
figure { margin: 16px 0 24px; page-break-inside: avoid; break-inside: avoid; }
figure svg { width: 100%; height: auto; max-width: 100%; border: 1px solid var(--rule); }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 16px; margin: 8px 0; font-size: 14px; }
dl.facts dt { color: var(--muted); }
dl.facts dd { margin: 0; }
code { font-size: 13px; background: var(--band); padding: 1px 4px; border-radius: 3px; }
@media print {
  body { font-size: 11pt; }
  main { max-width: none; padding: 0; }
  nav { display: none; }
  h2 { page-break-after: avoid; break-after: avoid; }
  .table-wrap { overflow: visible; }
  th.sort::after { content: ""; }
}
@page { size: A4; margin: 14mm; }
"#;

/// Sorts a table by the column whose header is clicked (numbers by `data-v`).
pub const SCRIPT: &str = r#"
document.querySelectorAll("table.sortable").forEach(function (table) {
  var head = table.tHead.rows[0];
  Array.prototype.forEach.call(head.cells, function (th, i) {
    th.classList.add("sort");
    th.addEventListener("click", function () {
      var body = table.tBodies[0];
      var rows = Array.prototype.filter.call(body.rows, function (r) { return !r.classList.contains("baseline"); });
      var up = th.dataset.dir !== "asc";
      th.dataset.dir = up ? "asc" : "desc";
      var key = function (r) {
        var c = r.cells[i];
        var v = c.dataset.v !== undefined ? parseFloat(c.dataset.v) : NaN;
        return isNaN(v) ? c.textContent.trim() : v;
      };
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (typeof x !== typeof y) { return typeof x === "number" ? -1 : 1; }
        return (x > y ? 1 : x < y ? -1 : 0) * (up ? 1 : -1);
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"#;
