//! The tagsight binary: parses the command line and hands over to the library.

use std::io::IsTerminal;
use std::process::ExitCode;

use clap::Parser;
use serde::Serialize;
use tagsight::config::{Cli, Command, Inspect, ServeArgs, TokenCommand};
use tagsight::vision::{HogParams, LoadedImage, VisionError, hog};
use tracing_subscriber::EnvFilter;

fn main() -> ExitCode {
    // Colour only on a terminal, and never when NO_COLOR is set (https://no-color.org): a log
    // redirected to a file or a journal gets no escape codes.
    let colour = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
    tracing_subscriber::fmt()
        .with_env_filter(
            EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(colour)
        .init();
    let cli = Cli::parse();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("a tokio runtime");
    let result = runtime.block_on(async move {
        match cli.command {
            Command::Serve(args) => serve(*args).await,
            Command::Healthcheck { url } => tagsight::healthcheck::check(&url).await,
            Command::Openapi => {
                print!("{}", tagsight::api::openapi::yaml());
                Ok(())
            }
            Command::Backup { database, out } => tagsight::store::backup(&database, &out)
                .await
                .map(|()| println!("backed up {database} to {}", out.display()))
                .map_err(Into::into),
            Command::Demo { bind, seed } => tagsight::demo::run(bind, seed)
                .await
                .map_err(|e| e as Box<dyn std::error::Error>),
            Command::Inspect(Inspect::Hog {
                image,
                window,
                stride,
            }) => inspect_hog(&image, window, stride)
                .map(|json| println!("{json}"))
                .map_err(Into::into),
            Command::Inspect(Inspect::Llrp { target, seconds }) => {
                inspect_llrp(&target, seconds).await
            }
            Command::Eval {
                seed,
                seeds: None,
                quick,
                pyramid,
                out,
            } => evaluate(&eval_options(seed, quick, pyramid), &out),
            Command::Eval {
                seeds: Some(seeds),
                quick,
                pyramid,
                out,
                ..
            } => evaluate_seeds(&seeds.0, quick, pyramid, &out),
            Command::Token(command) => token(command).await,
        }
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            let mut message = error.to_string();
            let mut source = error.source();
            while let Some(inner) = source {
                message.push_str(": ");
                message.push_str(&inner.to_string());
                source = inner.source();
            }
            eprintln!("tagsight: {message}");
            ExitCode::FAILURE
        }
    }
}

fn eval_options(
    seed: u64,
    quick: bool,
    pyramid: tagsight::vision::PyramidMode,
) -> tagsight::eval::EvalOptions {
    let options = if quick {
        tagsight::eval::EvalOptions::quick(seed)
    } else {
        tagsight::eval::EvalOptions::paper(seed)
    };
    tagsight::eval::EvalOptions { pyramid, ..options }
}

fn evaluate_seeds(
    seeds: &[u64],
    quick: bool,
    pyramid: tagsight::vision::PyramidMode,
    out: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let report =
        tagsight::eval::seeds::run_seeds(seeds, |seed| eval_options(seed, quick, pyramid), out)?;
    let markdown = tagsight::eval::seeds::markdown(&report);
    print!("{markdown}");
    println!("report in {}", out.join("seeds.md").display());
    Ok(())
}

fn evaluate(
    options: &tagsight::eval::EvalOptions,
    out: &std::path::Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let report = tagsight::eval::run(options, out)?;
    for target in &report.targets {
        let value = target.value.map_or("-".into(), |v| format!("{v:.3}"));
        let verdict = if target.met { "met" } else { "NOT MET" };
        println!(
            "{:<75} {value:>10}  target {:<40} {verdict}",
            target.what, target.target
        );
    }
    println!("report in {}", out.display());
    Ok(())
}

/// `tagsight inspect hog`: the dense descriptors of an image file as JSON
/// `{"window":[w,h],"positions":[[x,y],...],"descriptors":[[...],...]}`, with the paper's block
/// layout and the given window, in OpenCV's `compute(img, (stride, stride))` order. Gray files
/// are used as gray, colour files as RGB (max-gradient channel).
fn inspect_hog(
    image_path: &std::path::Path,
    window: (usize, usize),
    stride: usize,
) -> Result<String, VisionError> {
    let params = HogParams::with_window(window.0, window.1);
    params.validate()?;
    let image = LoadedImage::open(image_path)?;
    let descriptors = hog::compute(image.view(), &params, (stride, stride))?;
    #[derive(Serialize)]
    struct Inspect<'a> {
        window: [usize; 2],
        positions: Vec<[usize; 2]>,
        descriptors: Vec<&'a [f32]>,
    }
    let out = Inspect {
        window: [window.0, window.1],
        positions: descriptors.positions.iter().map(|&(x, y)| [x, y]).collect(),
        descriptors: descriptors.iter().map(|(_, d)| d).collect(),
    };
    Ok(serde_json::to_string(&out).expect("serialising numbers cannot fail"))
}

async fn inspect_llrp(target: &str, seconds: u64) -> Result<(), Box<dyn std::error::Error>> {
    use tagsight::ingest::llrp::inspect;
    let config = inspect::target_config(target)?;
    let listen_for = std::time::Duration::from_secs(seconds);
    let summary = inspect::inspect(config, listen_for, &mut std::io::stdout()).await?;
    print!("{summary}");
    Ok(())
}

/// `tagsight token create | list | revoke`, straight on the database.
async fn token(command: TokenCommand) -> Result<(), Box<dyn std::error::Error>> {
    use tagsight::service::tokens;
    use tagsight::store::Store;
    match command {
        TokenCommand::Create {
            database,
            role,
            name,
            site,
        } => {
            let store = Store::open(&database).await?;
            let created = tokens::create(&store, role, &name, site).await;
            store.close().await;
            let (stored, token) = created?;
            println!(
                "created {} token {:?} (id {}); it is shown once, keep it now:",
                stored.role.as_str(),
                stored.name,
                stored.id
            );
            println!("{token}");
        }
        TokenCommand::List { database } => {
            let store = Store::open(&database).await?;
            let listed = tokens::list(&store).await;
            store.close().await;
            println!(
                "{:<6} {:<24} {:<10} {:<6} {:<26} revoked",
                "id", "name", "role", "site", "created"
            );
            for t in listed? {
                println!(
                    "{:<6} {:<24} {:<10} {:<6} {:<26} {}",
                    t.id,
                    t.name,
                    t.role.as_str(),
                    t.site_id.map_or("-".to_owned(), |s| s.to_string()),
                    t.created_at.to_rfc3339(),
                    t.revoked_at.map_or("-".to_owned(), |r| r.to_rfc3339())
                );
            }
        }
        TokenCommand::Revoke { database, name } => {
            let store = Store::open(&database).await?;
            let revoked = tokens::revoke(&store, &name).await;
            store.close().await;
            revoked?;
            println!("revoked token {name:?}");
        }
    }
    Ok(())
}

async fn serve(args: ServeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let settings = args.settings()?;
    let listener = tagsight::app::bind(args.bind).await?;
    let (state, stopping) = tagsight::app::state_with(&args.database, settings).await?;
    let addr = listener.local_addr()?;
    if let Err(refused) = tagsight::app::check_exposure(&state.store, addr).await {
        state.store.close().await;
        return Err(refused.into());
    }
    let signal = tagsight::app::shutdown_signal();
    // One line on stdout once bound, so scripts and browser tests can find a :0 port.
    println!("tagsight listening on http://{}", listener.local_addr()?);
    tagsight::app::serve(listener, state, stopping, signal).await?;
    Ok(())
}
