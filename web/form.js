// The "New run" form: the RunConfig it sends (POST /api/runs) and the server's errors shown
// next to the inputs they name. The advanced fields sit behind a <details> disclosure; their
// defaults are the paper's impact config (configs/paper-impact.json).

const $ = (id) => document.getElementById(id);

function numberOrRaw(text) {
  const s = text.trim();
  if (s === '') return undefined;
  const x = Number(s);
  return Number.isFinite(x) ? x : s;
}

/** Number inputs of the form: RunConfig field -> input id. */
const NUMBER_FIELDS = {
  nodes: 'f-nodes', seed: 'f-seed', breaking_strain: 'f-strain', damping: 'f-damping',
  max_time: 'f-max-time', quiet_time: 'f-quiet-time', thickness: 'f-thickness',
  rotational_damping: 'f-rot-damping',
};
/** Choices of the form: RunConfig field -> select id. */
const CHOICE_FIELDS = { bond_model: 'f-bond-model', cross_section: 'f-cross-section', integrator: 'f-integrator' };

/** The RunConfig the form would send; an empty input is left out (the server's default). */
export function buildConfig() {
  const kind = $('f-kind').value;
  const strength = numberOrRaw($('f-strength').value);
  const loading = kind === 'pressure'
    ? { kind: 'pressure', pressure_ratio: strength, vent: $('f-vent').checked }
    : { kind: 'impact', energy_ratio: strength };
  const cfg = {};
  for (const [field, id] of Object.entries(NUMBER_FIELDS)) cfg[field] = numberOrRaw($(id).value);
  for (const [field, id] of Object.entries(CHOICE_FIELDS)) cfg[field] = $(id).value || undefined;
  cfg.record = $('f-record').checked;
  cfg.loading = loading;
  for (const k of Object.keys(cfg)) if (cfg[k] === undefined) delete cfg[k];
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
    const fields = [...document.querySelectorAll('.field[data-field]')];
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

export function updateStrengthLabel() {
  const pressure = $('f-kind').value === 'pressure';
  $('f-strength-label').textContent = pressure ? 'Pressure P0 / P*' : 'Energy E0 / E*';
  $('f-strength-hint').textContent = pressure ? 'P* = 2 E h εc / R (ideal burst pressure)' : 'E* = M v*² / 2, v* = εc √(2E/ρ)';
  $('f-vent').disabled = !pressure;
}
