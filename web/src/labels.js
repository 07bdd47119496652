// The labels of the motion chosen as the query (issue 21): its given labels, and apart from them
// the labels `mocapdb suggest --apply` proposed, each with its confidence. On a server started
// with --write each suggestion has Accept (it becomes a given label) and Reject (it is removed)
// buttons, which POST /api/motions/ID/suggested_labels/KEY/accept or .../reject; a read-only
// server shows the suggestions without buttons. The server's answer (the motion afterwards) is
// what the panel shows next; a refused decision leaves it as it was, with the server's message.

import { decideSuggestion } from './api.js';

// "82 %": a confidence in 0..1 as a whole percentage.
export function confidenceText(confidence) {
  return `${Math.round(Number(confidence) * 100)} %`;
}

// The suggestions of a motion as one line ("content≈walk 82 %"), for the archive list's title.
export function suggestionText(suggested) {
  return Object.entries(suggested || {})
    .map(([key, s]) => `${key}≈${s.value} ${confidenceText(s.confidence)}`)
    .join(' ');
}

export class LabelPanel {
  // el: the panel's element; writable(): whether decisions may be sent; onChange(motion) after a
  // decision was stored; onStatus(message) and onError(err) for the page's status line.
  constructor(el, { writable, onChange, onStatus, onError }) {
    this.el = el;
    this.writable = writable;
    this.onChange = onChange || (() => {});
    this.onStatus = onStatus || (() => {});
    this.onError = onError || (() => {});
    this.motion = null;
    this.show(null);
  }

  // motion: as GET /api/motions/ID gives it, or null (an upload, or nothing chosen).
  show(motion) {
    this.motion = motion;
    const el = this.el;
    el.replaceChildren();
    el.hidden = !motion;
    if (!motion) return;
    const given = document.createElement('div');
    given.className = 'given-labels';
    for (const [key, value] of Object.entries(motion.labels || {})) {
      const span = document.createElement('span');
      span.className = 'label given';
      span.dataset.testid = 'given-label';
      span.dataset.key = key;
      span.dataset.value = value;
      span.textContent = `${key}=${value}`;
      given.append(span);
    }
    if (!given.children.length) given.textContent = 'no given labels';
    el.append(given);
    const suggested = Object.entries(motion.suggested_labels || {});
    if (!suggested.length) return;
    const list = document.createElement('div');
    list.className = 'suggested-labels';
    const title = document.createElement('span');
    title.className = 'muted';
    title.textContent = 'suggested:';
    list.append(title);
    const canDecide = this.writable();
    for (const [key, s] of suggested) {
      const item = document.createElement('span');
      item.className = 'label suggested';
      item.dataset.testid = 'suggested-label';
      item.dataset.key = key;
      item.dataset.value = s.value;
      item.dataset.confidence = String(s.confidence);
      item.title = `${s.method || 'suggested'}, ${s.suggested_at || ''}`;
      const text = document.createElement('span');
      text.className = 'text';
      text.textContent = `${key}≈${s.value} ${confidenceText(s.confidence)}`;
      item.append(text);
      if (canDecide) {
        item.append(this.button('Accept', 'accept', key), this.button('Reject', 'reject', key));
      }
      list.append(item);
    }
    el.append(list);
  }

  button(text, action, key) {
    const button = document.createElement('button');
    button.type = 'button';
    button.textContent = text;
    button.dataset.testid = `${action}-suggestion`;
    button.dataset.key = key;
    button.addEventListener('click', () => this.decide(key, action));
    return button;
  }

  async decide(key, action) {
    const motion = this.motion;
    if (!motion) return;
    for (const b of this.el.querySelectorAll('button')) b.disabled = true;
    try {
      const reply = await decideSuggestion(motion.id, key, action);
      if (this.motion?.id !== motion.id) return; // another motion was chosen meanwhile
      this.show(reply.motion);
      this.onStatus(`${motion.name}: ${reply.action} ${key}=${reply.value}`);
      this.onChange(reply.motion);
    } catch (err) {
      for (const b of this.el.querySelectorAll('button')) b.disabled = false;
      this.onError(err);
    }
  }
}
