// The archive browser: one dropdown per label key (values from GET /api/archive), a free SQL
// where box, and the list of motions that pass the filter. The where expression is built here
// and nowhere else, so quoting lives in one place: values are SQL string literals with single
// quotes doubled; keys that are not plain identifiers are double-quoted the same way.

import { getArchive, listMotions } from './api.js';
import { suggestionText } from './labels.js';

// How many motions the list shows at most; the count line says when more matched.
const kListLimit = 500;

export function quoteSqlString(value) {
  return "'" + String(value).replace(/'/g, "''") + "'";
}

export function quoteSqlIdentifier(name) {
  return /^[A-Za-z_][A-Za-z0-9_]*$/.test(name) ? name : '"' + String(name).replace(/"/g, '""') + '"';
}

// selections: {labelKey: value} (empty values are ignored); free: the user's own SQL.
export function buildWhere(selections, free) {
  const parts = [];
  for (const [key, value] of Object.entries(selections)) {
    if (value === '' || value === undefined || value === null) continue;
    parts.push(`${quoteSqlIdentifier(key)} = ${quoteSqlString(value)}`);
  }
  const own = (free || '').trim();
  // Parenthesised so an OR in the free box cannot escape the dropdowns' AND.
  if (own) parts.push(parts.length ? `(${own})` : own);
  return parts.join(' AND ');
}

export function labelText(labels) {
  return Object.entries(labels || {})
    .filter(([key]) => key !== 'dataset')
    .map(([key, value]) => `${key}=${value}`)
    .join(' ');
}

export class ArchiveBrowser {
  // els: {info, filters, where, apply, clear, count, list}; onPick(motion) when a row is chosen.
  constructor(els, { onPick, onError, onFilter }) {
    this.els = els;
    this.onPick = onPick;
    this.onError = onError;
    this.onFilter = onFilter || (() => {});
    this.selects = new Map();
    this.selectedId = null;
    this.motions = [];
    this.archive = null;
    els.apply.addEventListener('click', () => this.refresh());
    els.where.addEventListener('keydown', (event) => {
      if (event.key === 'Enter') this.refresh();
    });
    els.clear.addEventListener('click', () => {
      for (const select of this.selects.values()) select.value = '';
      els.where.value = '';
      this.refresh();
    });
  }

  async load() {
    this.archive = await getArchive();
    const { info, filters } = this.els;
    info.textContent = `${this.archive.path} · ${this.archive.motions} motions` +
      (this.archive.read_only ? ' · read-only' : '') +
      (this.archive.ready === false ? ' · needs `mocapdb reindex` before queries' : '');
    filters.replaceChildren();
    this.selects.clear();
    for (const key of Object.keys(this.archive.labels || {}).sort()) {
      const values = this.archive.labels[key];
      const label = document.createElement('label');
      label.className = 'filter';
      const name = document.createElement('span');
      name.textContent = key;
      const select = document.createElement('select');
      select.dataset.testid = `filter-${key}`;
      select.id = `filter-${key}`;
      select.append(new Option('any', ''));
      for (const value of values) select.append(new Option(String(value), String(value)));
      // A dropdown applies at once; the free box waits for Enter or Apply.
      select.addEventListener('change', () => this.refresh());
      label.append(name, select);
      filters.append(label);
      this.selects.set(key, select);
    }
    await this.refresh();
  }

  where() {
    const selections = {};
    for (const [key, select] of this.selects) selections[key] = select.value;
    return buildWhere(selections, this.els.where.value);
  }

  async refresh() {
    const where = this.where();
    this.onFilter(where);
    let reply;
    try {
      reply = await listMotions({ where, limit: kListLimit });
    } catch (err) {
      this.els.count.textContent = 'filter failed';
      this.onError(err);
      return;
    }
    this.motions = reply.motions || [];
    const shown = this.motions.length;
    const total = reply.count ?? shown;
    this.els.count.textContent = total > shown ? `${shown} of ${total} motions shown`
      : `${total} motion${total === 1 ? '' : 's'}` + (where ? ' match' : '');
    this.render();
  }

  render() {
    const body = this.els.list;
    body.replaceChildren();
    for (const motion of this.motions) {
      const row = document.createElement('tr');
      row.dataset.testid = 'motion-row';
      row.dataset.motionId = String(motion.id);
      row.dataset.name = motion.name;
      row.tabIndex = 0;
      if (motion.id === this.selectedId) row.classList.add('selected');
      // Values only: the keys are the dropdowns' names above, and the column stays narrow.
      const values = Object.entries(motion.labels || {})
        .filter(([key]) => key !== 'dataset')
        .map(([, value]) => value)
        .join(' · ');
      const cells = [motion.name, String(motion.frames), values];
      for (const text of cells) {
        const cell = document.createElement('td');
        cell.textContent = text;
        row.append(cell);
      }
      // Suggested values apart from the given ones, marked as such (labels.js).
      const suggested = Object.values(motion.suggested_labels || {});
      if (suggested.length) {
        const mark = document.createElement('span');
        mark.className = 'suggested';
        mark.dataset.testid = 'row-suggested';
        mark.textContent = suggested.map((s) => `${s.value}?`).join(' · ');
        row.lastChild.append(values ? ' ' : '', mark);
      }
      row.title = `${motion.name}: ${motion.frames} frames at ${motion.fps} Hz, ` +
        `${motion.joints} joints; ${labelText(motion.labels)}` +
        (suggested.length ? `; suggested ${suggestionText(motion.suggested_labels)}` : '');
      const pick = () => {
        this.select(motion.id);
        this.onPick(motion);
      };
      row.addEventListener('click', pick);
      row.addEventListener('keydown', (event) => {
        if (event.key === 'Enter') pick();
      });
      body.append(row);
    }
  }

  // Marks the row of the current query (null when the query is an upload).
  select(id) {
    this.selectedId = id;
    for (const row of this.els.list.children) {
      row.classList.toggle('selected', row.dataset.motionId === String(id));
    }
  }
}
