//! `refshare view`: the viewer's page of a model at its capture (`refshare-viewer`, docs/viewer.md),
//! written atomically and served on request.

use crate::util;
use anyhow::{Context, Result};
use refshare::model_file::ModelFile;
use refshare::registry;
use refshare_viewer::page::{scene_page, Page};
use std::path::PathBuf;

/// Arguments of `refshare view`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file written by `refshare fit`.
    #[arg(long)]
    pub model: PathBuf,
    /// Capture directory the model is shown at (its geometry, camera and photographs).
    #[arg(long)]
    pub capture: PathBuf,
    /// The HTML file to write.
    #[arg(long, default_value = "viewer.html")]
    pub out: PathBuf,
    /// Replace an existing --out.
    #[arg(long)]
    pub force: bool,
    /// Also serve the page at http://127.0.0.1:PORT/ until interrupted.
    #[arg(long)]
    pub serve: bool,
    /// Port of --serve.
    #[arg(long, default_value_t = 8714, requires = "serve")]
    pub port: u16,
}

/// Run `refshare view`.
pub fn run(args: Args) -> Result<()> {
    util::check_output_file(&args.out, args.force, "--out")?;
    let file = ModelFile::load(&args.model)?;
    let model = registry::model_from_file(&file)?;
    let scene = super::multiview::load_scene(&args.capture)?;
    if let refshare::scene::Scene::OneView(capture) = &scene {
        util::warn_if_other_capture(&file, (capture.width(), capture.height()), &args.capture);
    }
    let page = scene_page(&file, model.as_ref(), &scene)
        .with_context(|| format!("--model {}", args.model.display()))?;
    write_page(&args, &page)
}

/// Write the page atomically, say so, and serve it if asked.
fn write_page(args: &Args, page: &Page) -> Result<()> {
    refshare::capture::fsutil::atomic_write(&args.out, |out| {
        std::io::Write::write_all(out, page.html.as_bytes())
    })?;
    println!(
        "wrote {} ({:.1} MB): {}, open it in a browser (WebGL2; no network needed)",
        args.out.display(),
        page.html.len() as f64 / 1e6,
        page.what
    );
    if args.serve {
        serve(&page.html, args.port)?;
    }
    Ok(())
}

/// Serve `html` to every request on 127.0.0.1:`port` until the process is stopped.
fn serve(html: &str, port: u16) -> Result<()> {
    use std::io::{Read, Write};
    let listener = std::net::TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("--port: cannot listen on 127.0.0.1:{port}"))?;
    println!("serving at http://127.0.0.1:{port}/ (Ctrl-C to stop)");
    for stream in listener.incoming() {
        let Ok(mut stream) = stream else { continue };
        let mut request = [0u8; 4096];
        let _ = stream.read(&mut request);
        let head = format!("HTTP/1.1 200 OK\r\nContent-Type: text/html; charset=utf-8\r\nContent-Length: {}\r\nConnection: close\r\n\r\n", html.len());
        let _ = stream.write_all(head.as_bytes()).and_then(|_| stream.write_all(html.as_bytes()));
    }
    Ok(())
}
