// The representations the API offers, by `Accept`, and downloading one.

import { post } from "./api.js";

// `earth`: needs a contour in lon/lat or an `origin`.
const JSON_ = { type: "application/json", name: "JSON", ext: "json" };
const GEOJSON = { type: "application/geo+json", name: "GeoJSON (WGS 84)", ext: "geojson", earth: true };
const CSV = { type: "text/csv", name: "CSV table", ext: "csv" };
const SVG = { type: "image/svg+xml", name: "SVG map", ext: "svg" };
const MCAP = { type: "application/x-mcap", name: "Foxglove MCAP", ext: "mcap" };

/** A plan's formats (`POST /v1/plans`). */
export const PLAN_FORMATS = [
  JSON_, GEOJSON, CSV, SVG,
  { type: "application/vnd.nav2.path+json", name: "Nav2 nav_msgs/Path (JSON)", ext: "path.json" },
  { type: "application/vnd.nav2.path+yaml", name: "Nav2 nav_msgs/Path (YAML)", ext: "path.yaml" },
  { type: "application/vnd.nav2.follow-waypoints+json", name: "Nav2 FollowWaypoints goal (JSON)", ext: "goal.json" },
  { type: "application/vnd.nav2.follow-waypoints+yaml", name: "Nav2 FollowWaypoints goal (YAML)", ext: "goal.yaml" },
  { type: "application/vnd.nav2.follow-gps-waypoints+json", name: "Nav2 FollowGPSWaypoints goal (JSON)", ext: "gps.json", earth: true },
  { type: "application/vnd.nav2.follow-gps-waypoints+yaml", name: "Nav2 FollowGPSWaypoints goal (YAML)", ext: "gps.yaml", earth: true },
  { type: "application/vnd.vda5050.order+json", name: "VDA 5050 order", ext: "order.json" },
  { type: "application/vnd.qgroundcontrol.plan+json", name: "QGroundControl .plan", ext: "plan", earth: true },
  MCAP,
];

/** One robot's simulation's formats (`POST /v1/simulations`). */
export const SIMULATION_FORMATS = [JSON_, GEOJSON, CSV, SVG, MCAP];

/** A fleet simulation's formats (`POST /v1/fleet/simulations`). */
export const FLEET_SIMULATION_FORMATS = [JSON_, SVG, GEOJSON];

/** Fills `select` with `formats`, keeping the chosen type when offered. */
export function offerFormats(select, formats, onEarth) {
  const chosen = select.value;
  select.replaceChildren(...formats.map((f) => {
    const option = document.createElement("option");
    option.value = f.type;
    option.textContent = f.earth && !onEarth ? `${f.name}: needs an origin or lon/lat` : f.name;
    option.disabled = Boolean(f.earth && !onEarth);
    return option;
  }));
  if (formats.some((f) => f.type === chosen && !(f.earth && !onEarth))) select.value = chosen;
}

/** Fetches `body` from `path` as `format` and saves it as a file. */
export async function download(path, body, format, stem) {
  const response = await post(path, body, { accept: format.type });
  const blob = await response.blob();
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = `${stem}.${format.ext}`;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
  return { name: a.download, bytes: blob.size };
}
