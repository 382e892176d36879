// The "New run" form: the RunConfig it sends (POST /api/runs) and the server's errors shown
// next to the inputs they name. The advanced fields sit behind a <details> disclosure; their
// defaults are the paper's impact config (configs/paper-impact.json). The plate's own fields
// (gap, contact stiffness, friction) show only for the plate loading; venting and the gas leak
// apply to pressure only.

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
  rotational_damping: 'f-rot-damping', fragment_damping: 'f-frag-damping',
  fragment_damping_start: 'f-frag-damping-start', dt_fraction: 'f-dt-fraction',
  relax_fraction: 'f-relax-fraction',
};
/** Choices of the form: RunConfig field -> select id. */
const CHOICE_FIELDS = { bond_model: 'f-bond-model', cross_section: 'f-cross-section', integrator: 'f-integrator' };
/** The plate's inputs: loading field -> input id. */
const PLATE_FIELDS = { gap: 'f-gap', contact_stiffness: 'f-contact-stiffness', friction: 'f-friction' };

/** The `loading` of the form: impact and plate by energy ratio or speed (`f-strength-as`). */
function buildLoading() {
  const kind = $('f-kind').value;
  const strength = numberOrRaw($('f-strength').value);
  if (kind === 'pressure') {
    const loading = { kind, pressure_ratio: strength, vent: $('f-vent').checked, leak_speed: numberOrRaw($('f-leak-speed').value) };
    // A sealed gas (0, the default) is left out, as the server writes it.
    if (loading.leak_speed === undefined || loading.leak_speed === 0) delete loading.leak_speed;
    return loading;
  }
  const loading = { kind, [$('f-strength-as').value]: strength };
  if (kind === 'plate') for (const [field, id] of Object.entries(PLATE_FIELDS)) loading[field] = numberOrRaw($(id).value);
  for (const k of Object.keys(loading)) if (loading[k] === undefined) delete loading[k];
  return loading;
}

/** The RunConfig the form would send; an empty input is left out (the server's default). */
export function buildConfig() {
  const loading = buildLoading();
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

/** The strength input's label and hint for the loading, and which inputs apply to it. */
export function updateStrengthLabel() {
  const kind = $('f-kind').value;
  const pressure = kind === 'pressure';
  const speed = !pressure && $('f-strength-as').value === 'velocity';
  $('f-strength-label').textContent = pressure ? 'Pressure P0 / P*' : speed ? 'Speed v0 (m/s)' : 'Energy E0 / E*';
  $('f-strength-hint').textContent = pressure ? 'P* = 2 E h εc / R (ideal burst pressure)'
    : speed ? (kind === 'plate' ? 'toward the plate' : 'radial, outward') : 'E* = M v*² / 2, v* = εc √(2E/ρ)';
  $('f-strength-as-field').hidden = pressure;
  $('plate-fields').hidden = kind !== 'plate';
  $('f-vent').disabled = !pressure;
  $('f-leak-speed').disabled = !pressure;
}
