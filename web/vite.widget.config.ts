import { defineConfig } from "vite";

// The chat widget: one classic script (no module, no other file) that any page can load with a
// <script> tag; the service serves it as /widget.js beside the studio.
export default defineConfig({
  build: {
    outDir: "dist",
    emptyOutDir: false,
    sourcemap: false,
    lib: {
      entry: "src/widget/main.ts",
      name: "DmplChat",
      formats: ["iife"],
      fileName: () => "widget.js",
    },
  },
});
