// The "New run" form, built from the run config's JSON Schema that the server serves
// (GET /api/schema, generated from the one declaration of the fields): one input per field with
// the server's default, its range and unit as a hint and its meaning as a tooltip. The fields
// marked `x-basic` come first, the others sit behind the Advanced disclosure; each loading kind
// has its own group of fields, shown when it is chosen. The RunConfig it sends (POST /api/runs)
// leaves an empty input out (the server's default), and the server's errors are shown next to
// the inputs they name.

const $ = (id) => document.getElementById(id);

/** The loaded schema (set by initForm). */
let schema = null;

function numberOrRaw(text) {
  const s = text.trim();
  if (s === '') return undefined;
  const x = Number(s);
  return Number.isFinite(x) ? x : s;
}

/** `f-` and the dotted field path with `-` for `_` and `.`: `f-breaking-strain`, `f-pressure-leak-speed`. */
export function inputId(path) {
  return 'f-' + path.replace(/[._]/g, '-');
}

function types(prop) {
  return Array.isArray(prop.type) ? prop.type : [prop.type];
}

/** The choices of an enumerated field: [value, meaning] pairs, or null. */
function choices(prop) {
  if (Array.isArray(prop.oneOf) && prop.oneOf.every((v) => typeof v.const === 'string')) {
    return prop.oneOf.map((v) => [v.const, v.description || '']);
  }
  if (Array.isArray(prop.enum)) return prop.enum.map((v) => [v, '']);
  return null;
}

function short(x) {
  return Math.abs(x) >= 1e5 ? x.toExponential().replace('e+', 'e') : String(x);
}

/** `(0, 1]` from minimum / exclusiveMinimum / maximum, as docs/config.md writes it. */
function rangeText(prop) {
  const lo = prop.exclusiveMinimum ?? prop.minimum;
  const hi = prop.exclusiveMaximum ?? prop.maximum;
  if (lo === undefined && hi === undefined) return '';
  if (types(prop).includes('integer') && hi === undefined) return '';
  const lb = prop.exclusiveMinimum !== undefined ? '(' : '[';
  const rb = prop.exclusiveMaximum !== undefined ? ')' : ']';
  return `${lb}${lo === undefined ? '-∞' : short(lo)}, ${hi === undefined ? '∞' : short(hi)}${rb}`;
}

function element(tag, attrs = {}, text = '') {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) el.setAttribute(k, v);
  if (text) el.textContent = text;
  return el;
}

/** One field: a select, a checkbox or a text input, with the default `value` filled in. */
function fieldElement(path, prop, value) {
  const id = inputId(path);
  const name = path.split('.').pop();
  const label = name.replace(/_/g, ' ');
  const field = element('div', { class: 'field', 'data-field': path, title: prop.description || '' });
  const list = choices(prop);
  let input;
  if (list) {
    field.append(element('label', { for: id }, label));
    input = element('select', { id, name });
    for (const [v, about] of list) {
      const option = element('option', { value: v, title: about }, v.replace(/_/g, ' '));
      if (v === value) option.selected = true;
      input.append(option);
    }
    field.append(input);
  } else if (types(prop).includes('boolean')) {
    field.classList.add('check');
    input = element('input', { id, name, type: 'checkbox' });
    input.checked = value === true;
    const l = element('label');
    l.append(input, ` ${label}`);
    field.append(l);
  } else {
    field.append(element('label', { for: id }, label));
    const numeric = types(prop).includes('integer') ? 'numeric' : 'decimal';
    input = element('input', { id, name, type: 'text', inputmode: numeric, placeholder: value === null ? 'default' : undefined });
    input.value = value === null || value === undefined ? '' : String(value);
    field.append(input);
  }
  const hint = [rangeText(prop), prop['x-unit']].filter(Boolean).join(' ');
  if (hint) field.append(element('div', { class: 'hint' }, hint));
  field.append(element('div', { class: 'field-error', role: 'alert' }));
  return field;
}

function loadingVariants() {
  return schema.properties.loading.oneOf;
}

function variantKind(variant) {
  return variant.properties.kind.const;
}

/** The kind select and, per kind, its group of fields (the served default's kind chosen). */
function buildLoadingFields(container) {
  const loading = schema.properties.loading;
  const byDefault = loading.default || {};
  const kindField = element('div', { class: 'field', 'data-field': 'loading.kind loading', title: loading.description || '' });
  kindField.append(element('label', { for: 'f-kind' }, 'loading'));
  const select = element('select', { id: 'f-kind', name: 'kind' });
  for (const variant of loadingVariants()) {
    const kind = variantKind(variant);
    const option = element('option', { value: kind, title: variant.description || '' }, kind);
    if (kind === byDefault.kind) option.selected = true;
    select.append(option);
  }
  kindField.append(select, element('div', { class: 'field-error', role: 'alert' }));
  container.append(kindField);
  for (const variant of loadingVariants()) {
    const kind = variantKind(variant);
    const group = element('div', { id: `loading-${kind}`, class: 'row2 loading-kind', 'data-kind': kind });
    for (const [name, prop] of Object.entries(variant.properties)) {
      if (name === 'kind') continue;
      const value = kind === byDefault.kind && name in byDefault ? byDefault[name] : prop.default ?? null;
      const field = fieldElement(`loading.${name}`, prop, value);
      field.querySelector('input, select').id = inputId(`${kind}.${name}`);
      field.querySelector('label').setAttribute('for', inputId(`${kind}.${name}`));
      group.append(field);
    }
    container.append(group);
  }
  select.addEventListener('change', showChosenKind);
}

/** Shows the chosen loading kind's fields only. */
function showChosenKind() {
  const kind = $('f-kind').value;
  for (const group of document.querySelectorAll('.loading-kind')) group.hidden = group.dataset.kind !== kind;
}

/** Builds the form from the served schema into #basic-fields and #advanced-fields. */
export async function initForm() {
  const r = await fetch('/api/schema');
  if (!r.ok) throw new Error(`GET /api/schema: HTTP ${r.status}`);
  schema = await r.json();
  const basic = $('basic-fields');
  const advanced = $('advanced-fields');
  basic.replaceChildren();
  advanced.replaceChildren();
  for (const name of schema['x-order']) {
    const prop = schema.properties[name];
    if (name === 'loading') {
      buildLoadingFields($('loading-fields'));
      continue;
    }
    (prop['x-basic'] ? basic : advanced).append(fieldElement(name, prop, prop.default ?? null));
  }
  showChosenKind();
}

/** The value of a field's input, or undefined for an empty one; `none` is null. */
function inputValue(input) {
  if (input.type === 'checkbox') return input.checked;
  if (input.tagName === 'SELECT') return input.value || undefined;
  if (input.value.trim().toLowerCase() === 'none') return null;
  return numberOrRaw(input.value);
}

/** The `loading` of the form: the chosen kind and the non-empty fields of its group. */
function buildLoading() {
  const kind = $('f-kind').value;
  const loading = { kind };
  for (const input of $(`loading-${kind}`).querySelectorAll('input, select')) {
    const v = inputValue(input);
    if (v !== undefined) loading[input.name] = v;
  }
  // A sealed gas (a leak speed of 0, the default) is left out, as the server writes it.
  if (loading.leak_speed === 0) delete loading.leak_speed;
  return loading;
}

/** The RunConfig the form would send; an empty input is left out (the server's default). */
export function buildConfig() {
  const cfg = {};
  for (const name of schema['x-order']) {
    if (name === 'loading') {
      cfg.loading = buildLoading();
      continue;
    }
    const v = inputValue($(inputId(name)));
    if (v !== undefined) cfg[name] = v;
  }
  // A missing strength is left for the server to name.
  return cfg;
}

export function clearErrors() {
  for (const el of document.querySelectorAll('.field-error')) el.textContent = '';
  for (const el of document.querySelectorAll('.field.invalid')) el.classList.remove('invalid');
}

/** Shows the server's message next to the field it names (dotted path), else above Start. */
export function showError(field, message) {
  let target = null;
  if (field) {
    const f = String(field).replace(/^\./, '');
    // Of a loading field, the one of the chosen kind (the others are hidden).
    const fields = [...document.querySelectorAll('.field[data-field]')].filter((el) => !el.closest('[hidden]'));
    target = fields.find((el) => el.dataset.field.split(' ').includes(f))
      || fields.find((el) => el.dataset.field.split(' ').some((n) => f.startsWith(n + '.') || f.startsWith(n + '[')))
      || null;
  }
  if (target) {
    target.classList.add('invalid');
    target.querySelector('.field-error').textContent = message;
    // An error inside the closed disclosure would not be seen.
    const details = target.closest('details');
    if (details) details.open = true;
  } else {
    $('form-error').textContent = field ? `${field}: ${message}` : message;
  }
}

/**
 * Puts `value` into a field's input: empty for the default, `none` for a null where the
 * default is not null (an optional field turned off, which an empty input would not give).
 */
function setInput(input, value, byDefault) {
  if (input.type === 'checkbox') input.checked = value === true;
  else if (input.tagName === 'SELECT') { if (value != null) input.value = String(value); }
  else if (value === null || value === undefined) input.value = byDefault === null || byDefault === undefined ? '' : 'none';
  else input.value = String(value);
}

/**
 * Fills the form with a run's config (GET /api/runs/{id}'s `config`, advanced fields and the
 * loading included), so that "Run again" starts from it; shows what differs from the defaults.
 */
export function fillForm(cfg) {
  if (!schema || !cfg) return;
  for (const name of schema['x-order']) {
    if (name === 'loading') continue;
    const input = $(inputId(name));
    if (input) setInput(input, cfg[name], schema.properties[name].default);
  }
  const loading = cfg.loading || {};
  if (loading.kind) $('f-kind').value = loading.kind;
  showChosenKind();
  const group = $(`loading-${$('f-kind').value}`);
  const dl = schema.properties.loading.default || {};
  for (const input of group.querySelectorAll('input, select')) {
    setInput(input, loading[input.name], loading.kind === dl.kind ? dl[input.name] : undefined);
  }
  showDifferences();
}

/** Same value for the form: null, undefined and an empty input all mean the default. */
function same(a, b) {
  if (a === undefined || a === null) return b === undefined || b === null;
  if (typeof a === 'object' || typeof b === 'object') return JSON.stringify(a) === JSON.stringify(b);
  return a === b;
}

/**
 * The fields whose value in the form is not the default: [path, value, default]. A loading of
 * another kind than the default's differs as a whole (`loading.kind`), else field by field.
 */
export function differences() {
  if (!schema) return [];
  const cfg = buildConfig();
  const out = [];
  for (const name of schema['x-order']) {
    if (name === 'loading') continue;
    const d = schema.properties[name].default;
    if (!same(cfg[name], d)) out.push([name, cfg[name], d]);
  }
  const dl = schema.properties.loading.default || {};
  const l = cfg.loading;
  if (l.kind !== dl.kind) out.push(['loading.kind', l.kind, dl.kind]);
  for (const [k, v] of Object.entries(l)) {
    if (k === 'kind') continue;
    const d = l.kind === dl.kind ? dl[k] : undefined;
    if (!same(v, d)) out.push([`loading.${k}`, v, d]);
  }
  return out;
}

/** Marks the fields that differ from the defaults and lists them under the form. */
export function showDifferences() {
  const diffs = differences();
  const changed = new Set(diffs.map(([p]) => p));
  for (const el of document.querySelectorAll('.field[data-field]')) {
    el.classList.toggle('changed', el.dataset.field.split(' ').some((f) => changed.has(f)) && !el.closest('[hidden]'));
  }
  const text = (v) => (v === undefined || v === null ? 'default' : String(v));
  $('form-diff').textContent = diffs.length
    ? 'differs from the defaults: ' + diffs.map(([p, v, d]) => `${p} = ${text(v)} (${text(d)})`).join(' · ')
    : 'the defaults';
}
